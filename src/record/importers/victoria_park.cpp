// ACFR Victoria Park importer (see importers.hpp for the vehicle model and the frames).

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "import_support.hpp"
#include "vtb/core/input_file.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::record {

using nlohmann::json;
using detail::LineSource;

void VictoriaParkOptions::validate() const {
  if (dataset_dir.empty()) throw InputError("victoria-park: the data set folder is required");
  if (!(wheelbase_m > 0.0)) throw InputError("victoria-park: the wheelbase must be positive");
  if (!(encoder_offset_m >= 0.0)) throw InputError("victoria-park: the encoder offset must be >= 0");
  if (!std::isfinite(laser_x_m) || !std::isfinite(laser_y_m)) throw InputError("victoria-park: bad laser offset");
  if (!(tree_range_sigma_m > 0.0) || !(tree_bearing_sigma_rad > 0.0) || !(gps_sigma_m > 0.0)) {
    throw InputError("victoria-park: sigmas must be positive");
  }
  common.validate();
}

ImportSummary import_victoria_park(const VictoriaParkOptions& options) {
  const CommandInputs inputs;  // this import's inputs, none of an earlier command's
  options.validate();
  const auto& dir = options.dataset_dir;
  const std::filesystem::path odometry_path = dir / "vp_odometry.txt";
  const std::filesystem::path gps_path = dir / "vp_gps.txt";
  const std::filesystem::path laser_times_path = dir / "vp_laser_times.txt";
  const std::filesystem::path trees_path = dir / "vp_tree_detections.txt";
  for (const auto& p : {odometry_path, gps_path, laser_times_path, trees_path}) detail::require_file(p);

  detail::ImportSink sink(options.common, "victoria-park");
  for (const auto& p : {odometry_path, gps_path, laser_times_path, trees_path}) sink.add_source(p);
  const std::size_t odom_topic = sink.add_topic<Odometry>("odometry.odom", "odom");
  const std::size_t gps_topic = sink.add_topic<GpsFix>("gps.fix", "map");
  const std::size_t trees_topic = sink.add_topic<LandmarkObservations>(
      "trees.landmarks", options.trees_in_laser_frame ? std::string("laser") : std::string(kBaseLinkFrame));
  std::string line;

  // Odometry: rear-left encoder speed -> rear-axle-centre speed; bicycle model; zero-order hold.
  {
    LineSource in(odometry_path);
    const double L = options.wheelbase_m;
    const double H = options.encoder_offset_m;
    bool first = true;
    TimeNs last_t = 0;
    double last_v = 0.0;
    double last_w = 0.0;
    Odometry odo;
    while (in.next_data(line)) {
      sink.line_read(in);
      const auto l = detail::parse_vp_odometry_line(line, in.where());
      const TimeNs t = l.time;
      const double speed = l.speed_mps;
      const double steering = l.steering_rad;
      const double tan_steer = std::tan(steering);
      const double v = speed / (1.0 - tan_steer * H / L);
      const double w = v * tan_steer / L;
      if (!(std::abs(v) <= detail::kMaxSpeedMps) || !(std::abs(w) <= detail::kMaxTurnRateRadps)) {
        throw InputError(fmt::format("speed {} m/s and steering {} rad give v = {:g} m/s, w = {:g} rad/s at the rear "
                                     "axle: not plausible (|v| <= {:g} m/s, |w| <= {:g} rad/s)",
                                     speed, steering, v, w, detail::kMaxSpeedMps, detail::kMaxTurnRateRadps),
                         in.where(), "check the line, --wheelbase and the encoder offset");
      }
      if (!first) {
        const double dt = ns_to_seconds(t - last_t);
        if (dt > 0.0) {
          odo.pose = odo.pose * arc_increment(last_v, last_w, dt);
          odo.distance_m += std::abs(last_v) * dt;
          detail::check_dead_reckoned(odo.pose, in.where());
        }
      }
      first = false;
      odo.linear_velocity_mps = v;
      odo.angular_velocity_radps = w;
      sink.write(odom_topic, t, odo, in.where());
      last_t = std::max(last_t, t);
      last_v = v;
      last_w = w;
    }
    if (first) {
      throw InputError(fmt::format("{}: no odometry lines", in.name()), std::nullopt,
                       "the vehicle's odometry is required; is the data set complete?");
    }
  }

  // GPS fixes.
  {
    LineSource in(gps_path);
    const double var = options.gps_sigma_m * options.gps_sigma_m;
    std::uint64_t fixes = 0;
    while (in.next_data(line)) {
      sink.line_read(in);
      const auto l = detail::parse_vp_gps_line(line, in.where());
      GpsFix fix;
      fix.status = GpsFix::Status::kFix;
      fix.position = {l.x_m, l.y_m, 0.0};
      fix.covariance = {var, 0, 0, 0, var, 0, 0, 0, 100.0 * 100.0};
      sink.write(gps_topic, l.time, fix, in.where());
      ++fixes;
    }
    if (fixes == 0) sink.warn(fmt::format("{}: no GPS lines: the recording has no GPS fixes", in.name()));
  }

  // Laser scan times, then the detections of each scan.
  std::vector<TimeNs> scan_times;
  std::vector<SourceLocation> scan_where;
  {
    LineSource in(laser_times_path);
    while (in.next_data(line)) {
      sink.line_read(in);
      const auto l = detail::parse_vp_laser_time_line(line, in.where());
      const auto index = l.index;
      if (index != static_cast<long long>(scan_times.size())) {
        throw InputError(fmt::format("scan index {} where {} was expected (indices count up from 0)", index,
                                     scan_times.size()),
                         in.where());
      }
      scan_times.push_back(l.time);
      scan_where.push_back(in.where());
    }
    if (scan_times.empty()) {
      sink.warn(fmt::format("{}: no laser scan times: the recording has no tree observations", in.name()));
    }
  }
  std::vector<LandmarkObservations> scans(scan_times.size());
  {
    LineSource in(trees_path);
    long long last_index = -1;
    std::uint64_t detections = 0;
    while (in.next_data(line)) {
      sink.line_read(in);
      const auto l = detail::parse_vp_tree_line(line, in.where());
      const auto index = l.index;
      const TimeNs t = l.time;
      const double range = l.range_m;
      const double bearing = l.bearing_rad;
      const double diameter = l.diameter_m;
      if (index < 0 || index >= static_cast<long long>(scan_times.size())) {
        throw InputError(fmt::format("scan index {} is not in {}", index, laser_times_path.filename().string()),
                         in.where());
      }
      if (index < last_index) {
        throw InputError(fmt::format("scan index {} after {}: detections must be in scan order", index, last_index),
                         in.where());
      }
      last_index = index;
      const auto i = static_cast<std::size_t>(index);
      if (std::llabs(t - scan_times[i]) > 1'000'000) {
        throw InputError(fmt::format("time {:.3f} s differs from scan {}'s time {:.3f} s", ns_to_seconds(t), index,
                                     ns_to_seconds(scan_times[i])),
                         in.where());
      }
      const double laser_bearing = bearing - 0.5 * std::numbers::pi;
      LandmarkObservation o = LandmarkObservation::from_range_bearing("tree", range, laser_bearing, options.tree_range_sigma_m,
                                                             options.tree_bearing_sigma_rad);
      if (!options.trees_in_laser_frame) {
        o.x_m += options.laser_x_m;
        o.y_m += options.laser_y_m;
        o.range_m = std::hypot(o.x_m, o.y_m);
        o.bearing_rad = std::atan2(o.y_m, o.x_m);
      }
      o.diameter_m = diameter;
      scans[i].landmarks.push_back(std::move(o));
      sink.count("tree detections");
      ++detections;
    }
    if (detections == 0 && !scan_times.empty()) {
      sink.warn(fmt::format("{}: no tree detections: every laser scan is imported empty", in.name()));
    }
  }
  for (std::size_t i = 0; i < scans.size(); ++i) {
    if (scans[i].landmarks.empty()) sink.count("laser scans without tree detections");
    sink.write(trees_topic, scan_times[i], std::move(scans[i]), scan_where[i]);
  }

  const json details{{"wheelbase_m", options.wheelbase_m},
                     {"encoder_offset_m", options.encoder_offset_m},
                     {"laser_offset_m", {options.laser_x_m, options.laser_y_m}},
                     {"trees_frame", options.trees_in_laser_frame ? "laser" : "base_link (rear-axle centre)"},
                     {"tree_range_sigma_m", options.tree_range_sigma_m},
                     {"tree_bearing_sigma_rad", options.tree_bearing_sigma_rad},
                     {"gps_sigma_m", options.gps_sigma_m},
                     {"odometry_model",
                      "v = v_encoder / (1 - tan(steer) H / L) at the rear-axle centre, w = v tan(steer) / L, "
                      "previous command held until the next line"}};
  Isometry3 T_base_laser = Isometry3::Identity();
  T_base_laser.translation() = Vec3(options.laser_x_m, options.laser_y_m, 0.0);
  sink.frames({FrameLink{std::string(kBaseLinkFrame), "laser", T_base_laser, {}}});
  return sink.finish(details);
}

}  // namespace vtb::record
