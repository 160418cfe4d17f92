// CARMEN log importer (see importers.hpp for what is written and why).

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <set>

#include "import_support.hpp"
#include "vtb/core/input_file.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::record {

using nlohmann::json;
using detail::LineSource;

void CarmenOptions::validate() const {
  if (log.empty()) throw InputError("carmen: the log file is required");
  if (!(range_max_m > 0.0) || !(range_max_m <= 1e6)) throw InputError("carmen: --range-max must be in (0, 1e6] m");
  if (!(fov_deg > 0.0) || fov_deg > 360.0) throw InputError("carmen: --fov must be in (0, 360] degrees");
  common.validate();
}

ImportSummary import_carmen(const CarmenOptions& options) {
  const CommandInputs inputs;  // this import's inputs, none of an earlier command's
  options.validate();
  detail::require_file(options.log);  // notes the log as an input before the output is checked
  LineSource in(options.log);

  detail::ImportSink sink(options.common, "carmen");
  sink.add_source(options.log);
  const std::size_t scan_topic = sink.add_topic<LaserScan>("laser.scan", "laser");
  const std::size_t odom_topic = sink.add_topic<Odometry>("odometry.odom", "odom");

  std::map<std::string, std::string> params;
  std::map<std::string, SourceLocation> param_where;
  std::string line;
  std::uint64_t data_lines = 0;
  std::size_t azimuth_beams = 0;
  std::vector<float> azimuths;
  bool have_odom = false;
  Pose2 last_odom_pose;
  double distance_m = 0.0;
  const double fov = options.fov_deg * std::numbers::pi / 180.0;
  const auto range_max = static_cast<float>(options.range_max_m);

  detail::CarmenLine parsed;
  std::uint64_t scans = 0;
  std::uint64_t odometry = 0;
  std::set<std::string, std::less<>> seen_kinds;
  constexpr std::size_t kMaxOtherKinds = 100;  // distinct skip reasons kept; more are lumped together
  while (!sink.line_limit_reached(data_lines) && in.next_data(line)) {
    ++data_lines;
    sink.line_read(in);
    detail::parse_carmen_line(line, in.where(), parsed);
    if (parsed.kind == detail::CarmenLine::Kind::kLaser) {
      const std::size_t beams = parsed.ranges_m.size();
      if (beams != azimuth_beams) {
        const std::size_t steps = beams % 2 == 1 && beams > 1 ? beams - 1 : beams;
        azimuths.resize(beams);
        for (std::size_t i = 0; i < beams; ++i) {
          azimuths[i] = static_cast<float>(-0.5 * fov + fov * static_cast<double>(i) / static_cast<double>(steps));
        }
        azimuth_beams = beams;
      }
      LaserScan scan;
      scan.resize(beams);
      scan.range_min_m = 0.0F;
      scan.range_max_m = range_max;
      scan.azimuth_rad = azimuths;
      std::uint64_t no_return = 0;
      for (std::size_t i = 0; i < beams; ++i) {
        const double r = parsed.ranges_m[i];
        // Compared as double: a reading beyond the float range must not be cast.
        if (!(r > 0.0) || r >= options.range_max_m || static_cast<float>(r) >= range_max ||
            static_cast<float>(r) <= 0.0F) {
          scan.range_m[i] = LaserScan::kNoReturn;
          ++no_return;
        } else {
          scan.range_m[i] = static_cast<float>(r);
        }
        scan.hit_class[i] = HitClass::kNone;
      }
      sink.write(scan_topic, parsed.time, std::move(scan), in.where());
      ++scans;
      sink.count("laser beams", beams);
      sink.count("laser beams without return (reading >= range_max or <= 0)", no_return);
    } else if (parsed.kind == detail::CarmenLine::Kind::kOdometry) {
      Odometry odo;
      odo.pose = parsed.pose;
      odo.linear_velocity_mps = parsed.tv_mps;
      odo.angular_velocity_radps = parsed.rv_radps;
      if (have_odom) distance_m += std::hypot(odo.pose.x - last_odom_pose.x, odo.pose.y - last_odom_pose.y);
      odo.distance_m = distance_m;
      last_odom_pose = odo.pose;
      have_odom = true;
      sink.write(odom_topic, parsed.time, odo, in.where());
      ++odometry;
    } else if (parsed.kind == detail::CarmenLine::Kind::kParam) {
      if (!parsed.value_is_utf8) {
        sink.skip("PARAM with bytes that are not UTF-8 (not kept)");
        continue;
      }
      params[std::string(parsed.name)] = std::string(parsed.value);
      param_where[std::string(parsed.name)] = in.where();
      sink.skip("PARAM (kept in the metadata record carmen.params)");
    } else {
      // parse_carmen_line checked the name: letters, digits, '-', '_'.
      auto it = seen_kinds.find(parsed.name);
      if (it == seen_kinds.end() && seen_kinds.size() < kMaxOtherKinds) it = seen_kinds.emplace(parsed.name).first;
      if (it != seen_kinds.end()) {
        sink.skip(fmt::format("{} messages are not imported", parsed.name));
      } else {
        sink.skip(fmt::format("messages of further kinds (more than {} kinds) are not imported", kMaxOtherKinds));
      }
    }
  }
  if (scans == 0 && odometry == 0) {
    throw InputError(fmt::format("{}: no FLASER or ODOM lines ({} data lines): nothing to import", in.name(), data_lines),
                     std::nullopt, "is this the CARMEN log you meant?");
  }
  if (scans == 0) sink.warn(fmt::format("{}: no FLASER lines: the recording has no laser scans", in.name()));
  if (odometry == 0) sink.warn(fmt::format("{}: no ODOM lines: the recording has no odometry", in.name()));
  if (!params.empty()) sink.metadata("carmen.params", params);
  // The front laser's mount on the robot (PARAM robot_frontlaser_offset forward, _side_offset
  // left, _angular_offset yaw; 0 when the log does not give them).
  auto mount = [&](const std::string& name) {
    const auto it = params.find(name);
    return it == params.end() ? 0.0 : detail::parse_number(it->second, param_where.at(name), name);
  };
  Isometry3 T_base_laser = Isometry3::Identity();
  T_base_laser.translation() = Vec3(mount("robot_frontlaser_offset"), mount("robot_frontlaser_side_offset"), 0.0);
  T_base_laser.linear() = Eigen::AngleAxisd(mount("robot_frontlaser_angular_offset"), Vec3::UnitZ()).toRotationMatrix();
  sink.frames({FrameLink{std::string(kBaseLinkFrame), "laser", T_base_laser, {}}});
  const json details{{"range_max_m", options.range_max_m},
                     {"fov_deg", options.fov_deg},
                     {"max_lines", options.common.max_lines},
                     {"complete", !sink.line_limit_reached(data_lines)},
                     {"time", "ipc_timestamp"}};
  return sink.finish(details);
}

}  // namespace vtb::record
