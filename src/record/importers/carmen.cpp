// CARMEN log importer (see importers.hpp for what is written and why).

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "import_support.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::record {

using nlohmann::json;
using detail::LineSource;

void CarmenOptions::validate() const {
  if (log.empty()) throw InputError("carmen: the log file is required");
  if (!(range_max_m > 0.0) || !std::isfinite(range_max_m)) throw InputError("carmen: --range-max must be positive");
  if (!(fov_deg > 0.0) || fov_deg > 360.0) throw InputError("carmen: --fov must be in (0, 360] degrees");
  common.validate();
}

ImportSummary import_carmen(const CarmenOptions& options) {
  options.validate();
  detail::require_file(options.log);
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

  while (!sink.line_limit_reached(data_lines) && in.next_data(line)) {
    ++data_lines;
    sink.line_read(in);
    const auto f = detail::split_fields(line);
    const std::string_view kind = f.front();
    if (kind == "FLASER") {
      if (f.size() < 2) throw InputError("FLASER line without a beam count", in.where());
      const auto n = detail::parse_integer(f[1], in.where(), "num_readings");
      if (n < 1 || n > 100000) throw InputError(fmt::format("num_readings {} out of range", n), in.where());
      const auto beams = static_cast<std::size_t>(n);
      // FLASER n r_1..r_n x y theta odom_x odom_y odom_theta ipc_timestamp ipc_hostname logger_timestamp
      detail::expect_fields(f, beams + 11, in.where(), fmt::format("a FLASER line with {} readings", beams));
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
        const double r = detail::parse_number(f[2 + i], in.where(), fmt::format("range reading {}", i + 1));
        const auto rf = static_cast<float>(r);
        if (rf >= range_max || rf <= 0.0F) {
          scan.range_m[i] = LaserScan::kNoReturn;
          ++no_return;
        } else {
          scan.range_m[i] = rf;
        }
        scan.hit_class[i] = HitClass::kNone;
      }
      for (std::size_t k = 0; k < 6; ++k) (void)detail::parse_number(f[2 + beams + k], in.where(), "laser/odometry pose");
      const TimeNs t = detail::parse_time_ns(f[beams + 8], in.where(), "ipc_timestamp");
      sink.write(scan_topic, t, std::move(scan), in.where());
      sink.count("laser beams", beams);
      sink.count("laser beams without return (reading >= range_max or <= 0)", no_return);
    } else if (kind == "ODOM") {
      // ODOM x y theta tv rv accel ipc_timestamp ipc_hostname logger_timestamp
      detail::expect_fields(f, 10, in.where(), "an ODOM line (ODOM x y theta tv rv accel ipc_timestamp host logger_timestamp)");
      Odometry odo;
      odo.pose.x = detail::parse_number(f[1], in.where(), "x");
      odo.pose.y = detail::parse_number(f[2], in.where(), "y");
      odo.pose.theta = detail::parse_number(f[3], in.where(), "theta");
      odo.linear_velocity_mps = detail::parse_number(f[4], in.where(), "tv");
      odo.angular_velocity_radps = detail::parse_number(f[5], in.where(), "rv");
      (void)detail::parse_number(f[6], in.where(), "accel");
      const TimeNs t = detail::parse_time_ns(f[7], in.where(), "ipc_timestamp");
      if (have_odom) distance_m += std::hypot(odo.pose.x - last_odom_pose.x, odo.pose.y - last_odom_pose.y);
      odo.distance_m = distance_m;
      last_odom_pose = odo.pose;
      have_odom = true;
      sink.write(odom_topic, t, odo, in.where());
    } else if (kind == "PARAM") {
      if (f.size() < 3) throw InputError("PARAM line needs a name and a value", in.where());
      params[std::string(f[1])] = std::string(f[2]);
      param_where[std::string(f[1])] = in.where();
      sink.skip("PARAM (kept in the metadata record carmen.params)");
    } else {
      sink.skip(fmt::format("{} messages are not imported", kind));
    }
  }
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
