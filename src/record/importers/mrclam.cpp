// UTIAS MRCLAM importer (see importers.hpp for what is written and why).

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "import_support.hpp"
#include "vtb/board/types.hpp"
#include "vtb/core/input_file.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::record {

using nlohmann::json;
using detail::LineSource;

namespace {

Pose3DWithCovariance planar_truth(double x, double y, double theta) {
  Pose3DWithCovariance p;
  p.position = {x, y, 0.0};
  p.orientation = {std::cos(0.5 * theta), 0.0, 0.0, std::sin(0.5 * theta)};
  return p;
}

struct TruthPoint {
  TimeNs t;
  Pose2 pose;
};

/// Ground truth interpolated at `t` (clamped to the ends).
Pose2 truth_at(const std::vector<TruthPoint>& truth, TimeNs t) {
  if (truth.empty()) return {};
  auto it = std::lower_bound(truth.begin(), truth.end(), t, [](const TruthPoint& p, TimeNs s) { return p.t < s; });
  if (it == truth.begin()) return truth.front().pose;
  if (it == truth.end()) return truth.back().pose;
  const TruthPoint& b = *it;
  const TruthPoint& a = *(it - 1);
  const double f = b.t == a.t ? 0.0 : static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
  return {a.pose.x + f * (b.pose.x - a.pose.x), a.pose.y + f * (b.pose.y - a.pose.y),
          wrap_angle(a.pose.theta + f * wrap_angle(b.pose.theta - a.pose.theta))};
}

}  // namespace

void MrclamOptions::validate() const {
  if (dataset_dir.empty()) throw InputError("mrclam: the data set folder is required");
  if (robot < 1 || robot > 5) throw InputError(fmt::format("mrclam: --robot must be 1..5 (got {})", robot));
  if (!(range_sigma_m > 0.0) || !(bearing_sigma_rad > 0.0)) {
    throw InputError("mrclam: range and bearing sigmas must be positive");
  }
  if (!(tube_diameter_m >= 0.0)) throw InputError("mrclam: the tube diameter must be >= 0");
  common.validate();
}

std::map<int, int> read_mrclam_barcodes(const std::filesystem::path& path) {
  LineSource in(path);
  std::map<int, int> barcode_to_subject;
  std::string line;
  while (in.next_data(line)) {
    const auto l = detail::parse_mrclam_barcode_line(line, in.where());
    if (!barcode_to_subject.emplace(l.barcode, l.subject).second) {
      throw InputError(fmt::format("barcode {} listed twice", l.barcode), in.where());
    }
  }
  if (barcode_to_subject.empty()) throw InputError(fmt::format("{}: no barcodes in the file", in.name()));
  return barcode_to_subject;
}

std::vector<MrclamLandmark> read_mrclam_landmarks(const std::filesystem::path& path) {
  LineSource in(path);
  std::vector<MrclamLandmark> landmarks;
  std::string line;
  while (in.next_data(line)) {
    const auto parsed = detail::parse_mrclam_landmark_line(line, in.where());
    const MrclamLandmark l{parsed.subject, parsed.x_m, parsed.y_m, parsed.sigma_x_m, parsed.sigma_y_m};
    for (const auto& other : landmarks) {
      if (other.subject == l.subject) throw InputError(fmt::format("subject {} listed twice", l.subject), in.where());
    }
    landmarks.push_back(l);
  }
  if (landmarks.empty()) {
    throw InputError(fmt::format("{}: no landmarks in the file", in.name()), std::nullopt,
                     "the landmark map (map.csv) is made from it; is the data set complete?");
  }
  return landmarks;
}

std::string mrclam_map_csv(const std::vector<MrclamLandmark>& landmarks, double tube_diameter_m) {
  std::string csv = "id,class,x,y,z,diameter,height,sigma_xy\n";
  for (const auto& l : landmarks) {
    const double sigma_xy = std::sqrt(0.5 * (l.sigma_x_m * l.sigma_x_m + l.sigma_y_m * l.sigma_y_m));
    csv += fmt::format("{},tube,{},{},0,{},0,{}\n", l.subject, l.x_m, l.y_m, tube_diameter_m, sigma_xy);
  }
  return csv;
}

ImportSummary import_mrclam(const MrclamOptions& options) {
  const CommandInputs inputs;  // this import's inputs, none of an earlier command's
  options.validate();
  const auto& dir = options.dataset_dir;
  const std::filesystem::path barcodes_path = dir / "Barcodes.dat";
  const std::filesystem::path landmarks_path = dir / "Landmark_Groundtruth.dat";
  const std::filesystem::path odometry_path = dir / fmt::format("Robot{}_Odometry.dat", options.robot);
  const std::filesystem::path measurement_path = dir / fmt::format("Robot{}_Measurement.dat", options.robot);
  const std::filesystem::path truth_path = dir / fmt::format("Robot{}_Groundtruth.dat", options.robot);
  for (const auto& p : {barcodes_path, landmarks_path, odometry_path, measurement_path, truth_path}) {
    detail::require_file(p);
  }
  const auto barcodes = read_mrclam_barcodes(barcodes_path);
  const auto landmarks = read_mrclam_landmarks(landmarks_path);

  detail::ImportSink sink(options.common, "mrclam");
  for (const auto& p : {barcodes_path, landmarks_path, odometry_path, measurement_path, truth_path}) sink.add_source(p);
  const std::size_t odom_topic = sink.add_topic<Odometry>("odometry.odom", "odom");
  const std::size_t sight_topic = sink.add_topic<LandmarkObservations>("sightings.landmarks", std::string(kBaseLinkFrame));
  const std::size_t truth_topic = sink.add_topic<Pose3DWithCovariance>("truth.pose", "map", OutputRole::kGroundTruth);
  std::string line;

  // Ground truth (kept in memory for the optional odometry origin).
  std::vector<TruthPoint> truth;
  {
    LineSource in(truth_path);
    while (in.next_data(line)) {
      sink.line_read(in);
      const auto l = detail::parse_mrclam_truth_line(line, in.where());
      sink.write(truth_topic, l.time, planar_truth(l.x_m, l.y_m, l.theta_rad), in.where());
      truth.push_back({l.time, Pose2{l.x_m, l.y_m, l.theta_rad}});
    }
    if (truth.empty()) throw InputError(fmt::format("{}: no ground-truth lines", in.name()));
    std::stable_sort(truth.begin(), truth.end(), [](const TruthPoint& a, const TruthPoint& b) { return a.t < b.t; });
  }

  // Odometry: zero-order hold of each command until the next line.
  {
    LineSource in(odometry_path);
    bool first = true;
    TimeNs last_t = 0;
    double last_v = 0.0;
    double last_w = 0.0;
    Odometry odo;
    while (in.next_data(line)) {
      sink.line_read(in);
      const auto l = detail::parse_mrclam_odometry_line(line, in.where());
      const TimeNs t = l.time;
      const double v = l.v_mps;
      const double w = l.w_radps;
      if (first) {
        if (options.odometry_from_truth) odo.pose = truth_at(truth, t);
        first = false;
      } else {
        const double dt = ns_to_seconds(t - last_t);
        if (dt > 0.0) {
          odo.pose = odo.pose * arc_increment(last_v, last_w, dt);
          odo.distance_m += std::abs(last_v) * dt;
          detail::check_dead_reckoned(odo.pose, in.where());
        }
      }
      odo.linear_velocity_mps = v;
      odo.angular_velocity_radps = w;
      sink.write(odom_topic, t, odo, in.where());
      last_t = std::max(last_t, t);
      last_v = v;
      last_w = w;
    }
    if (first) {
      throw InputError(fmt::format("{}: no odometry lines", in.name()), std::nullopt,
                       "the odometry of the robot is required; is the data set complete?");
    }
  }

  // Sightings grouped per timestamp.
  {
    LineSource in(measurement_path);
    LandmarkObservations group;
    TimeNs group_t = 0;
    SourceLocation group_where;
    bool open = false;
    std::uint64_t measurement_lines = 0;
    std::set<long long> unknown_barcodes;
    const auto flush = [&] {
      if (open && !group.landmarks.empty()) sink.write(sight_topic, group_t, std::move(group), group_where);
      group = {};
      open = false;
    };
    while (in.next_data(line)) {
      sink.line_read(in);
      ++measurement_lines;
      const auto l = detail::parse_mrclam_measurement_line(line, in.where());
      const TimeNs t = l.time;
      const auto barcode = l.barcode;
      const double range = l.range_m;
      const double bearing = l.bearing_rad;
      if (open && t != group_t) flush();
      const auto it = barcode < 0 || barcode > 1000000 ? barcodes.end() : barcodes.find(static_cast<int>(barcode));
      if (it == barcodes.end()) {
        // One reason per unknown barcode, for the first 100 of them (Dataset6 has three).
        if (unknown_barcodes.size() < 100) unknown_barcodes.insert(barcode);
        if (unknown_barcodes.count(barcode) != 0) {
          sink.skip(fmt::format("barcode {} is not in Barcodes.dat", barcode));
        } else {
          sink.skip("further barcodes (more than 100) that are not in Barcodes.dat");
        }
        continue;
      }
      const int subject = it->second;
      std::string cls;
      if (subject >= 1 && subject <= 5) cls = "robot";
      else if (subject >= 6 && subject <= 20) cls = "tube";
      else {
        sink.skip(fmt::format("subject {} is neither a robot (1-5) nor a landmark (6-20)", subject));
        continue;
      }
      if (!open) {
        group_t = t;
        group_where = in.where();
        open = true;
      }
      LandmarkObservation o =
          LandmarkObservation::from_range_bearing(cls, range, bearing, options.range_sigma_m, options.bearing_sigma_rad);
      o.identity = subject;
      group.landmarks.push_back(std::move(o));
      sink.count(fmt::format("sightings of {}s", cls));
    }
    flush();
    if (measurement_lines == 0) {
      sink.warn(fmt::format("{}: no measurement lines: the recording has no landmark sightings", in.name()));
    }
  }

  sink.attach("map.csv", "text/csv", mrclam_map_csv(landmarks, options.tube_diameter_m));
  sink.count("map landmarks", landmarks.size());
  const json details{{"robot", options.robot},
                     {"range_sigma_m", options.range_sigma_m},
                     {"bearing_sigma_rad", options.bearing_sigma_rad},
                     {"tube_diameter_m", options.tube_diameter_m},
                     {"odometry_origin", options.odometry_from_truth ? "truth" : "zero"},
                     {"odometry_model", "commanded v, w held until the next line; pose integrated along arcs"}};
  sink.frames({});  // the sightings are in base_link already: no fixed frames
  return sink.finish(details);
}

}  // namespace vtb::record
