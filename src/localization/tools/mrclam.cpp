#include "mrclam.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "vtb/core/error.hpp"
#include "vtb/localization/odometry_input.hpp"

namespace vtb::localization::mrclam {
namespace {

constexpr double kEpoch = 1248444000.0;  // shortly before Dataset 6 starts; any fixed value works

// Rows of whitespace-separated numbers; '#' lines skipped; CR tolerated.
std::vector<std::vector<double>> read_table(const std::filesystem::path& path, std::size_t columns) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open MRCLAM file", SourceLocation{path.string()});
  std::vector<std::vector<double>> rows;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream ss(line);
    std::vector<double> row;
    double v = 0.0;
    while (ss >> v) row.push_back(v);
    if (!ss.eof() || row.size() != columns)
      throw InputError(fmt::format("expected {} numbers", columns), SourceLocation{path.string(), number});
    rows.push_back(std::move(row));
  }
  return rows;
}

struct Interpolated {
  bool ok = false;
  double x = 0, y = 0, theta = 0;
};

Interpolated interpolate(const std::vector<GroundTruthRecord>& gt, double t, double max_gap) {
  Interpolated r;
  auto it = std::lower_bound(gt.begin(), gt.end(), t, [](const GroundTruthRecord& g, double v) { return g.t < v; });
  if (it == gt.begin() || it == gt.end()) return r;
  const auto& b = *it;
  const auto& a = *(it - 1);
  if (b.t - a.t > max_gap) return r;
  const double f = (b.t > a.t) ? (t - a.t) / (b.t - a.t) : 0.0;
  r.ok = true;
  r.x = a.x + f * (b.x - a.x);
  r.y = a.y + f * (b.y - a.y);
  r.theta = wrap_angle(a.theta + f * wrap_angle(b.theta - a.theta));
  return r;
}

}  // namespace

const char* to_string(Identities identities) { return identities == Identities::known ? "known" : "hidden"; }

std::filesystem::path default_directory() {
  const char* env = std::getenv("VTB_DATA_DIR");
  const std::filesystem::path root = env && *env ? env : "/work/shared/data";
  return root / "mrclam" / "MRCLAM_Dataset6";
}

Dataset load(const std::filesystem::path& dir) {
  Dataset d;
  for (const auto& r : read_table(dir / "Landmark_Groundtruth.dat", 5))
    d.landmarks.push_back({static_cast<int>(r[0]), r[1], r[2], r[3], r[4]});
  for (const auto& r : read_table(dir / "Barcodes.dat", 2))
    d.subject_of_barcode[static_cast<int>(r[1])] = static_cast<int>(r[0]);
  for (int n = 1; n <= 5; ++n) {
    RobotLog& log = d.robots[static_cast<std::size_t>(n - 1)];
    for (const auto& r : read_table(dir / fmt::format("Robot{}_Odometry.dat", n), 3)) log.odometry.push_back({r[0], r[1], r[2]});
    for (const auto& r : read_table(dir / fmt::format("Robot{}_Measurement.dat", n), 4))
      log.measurements.push_back({r[0], static_cast<int>(r[1]), r[2], r[3]});
    for (const auto& r : read_table(dir / fmt::format("Robot{}_Groundtruth.dat", n), 4))
      log.ground_truth.push_back({r[0], r[1], r[2], r[3]});
    auto by_time = [](const auto& a, const auto& b) { return a.t < b.t; };
    // Unix times (1.2e9 s) have a resolution of 2e-7 s; the evaluation works in seconds since
    // the dataset's epoch instead.
    for (auto& r : log.odometry) r.t -= kEpoch;
    for (auto& r : log.measurements) r.t -= kEpoch;
    for (auto& r : log.ground_truth) r.t -= kEpoch;
    std::stable_sort(log.odometry.begin(), log.odometry.end(), by_time);
    std::stable_sort(log.measurements.begin(), log.measurements.end(), by_time);
    std::stable_sort(log.ground_truth.begin(), log.ground_truth.end(), by_time);
  }
  return d;
}

EvalOptions tuned_options() {
  EvalOptions o;
  auto& f = o.filter;
  f.global_particle_count = 30000;
  f.tracking_particle_count = 3000;
  f.seed = 1;
  f.likelihood.clutter_probability = 0.1;
  f.likelihood.clutter_density_per_m2 = 0.05;
  f.likelihood.gate_sigma = 4.0;
  f.likelihood.wide_weight = 0.2;
  f.likelihood.wide_inflation = 3.0;
  // Motion noise from mrclam_eval --calibrate (1 s odometry increments vs ground truth).
  f.motion.forward_var_per_m = 0.002;
  f.motion.forward_var_per_rad = 0.0002;
  f.motion.lateral_var_per_m = 0.0002;
  f.motion.heading_var_per_rad = 0.03;  // calibrated 0.009 over 1 s; long pauses need more
  f.motion.heading_var_per_m = 0.004;
  f.motion.xy_var_per_s = 1e-6;
  f.motion.heading_var_per_s = 1e-6;
  // Global search: keep alternatives (the hidden-identity map is nearly point-symmetric) for
  // at least 10 local maps and until the particles are within 0.2 m.
  f.threshold_end = 12.0;
  f.min_global_iterations = 10;
  f.convergence_spread_xy_m = 0.2;
  // Hidden identities: the landmark layout is nearly point-symmetric; the filter finds that
  // self-similarity in the map and keeps scoring the mirrored pose (see AmbiguityOptions).
  // Margin 8 nats chosen on seeds 1-3 (robots that locked onto the mirror switch back).
  f.ambiguity.check = true;
  f.ambiguity.switch_margin = 8.0;
  // Each mirrored alternative is a tracked cloud of 300 particles (scored as fairly as the main
  // one); with the grid, robot 1 stayed on the mirror for the whole first 300 s on seeds 1-2.
  f.ambiguity.shadow_particles = 300;
  o.sigma_range_m = 0.2;
  o.sigma_range_per_m = 0.03;
  o.sigma_bearing_rad = 0.008;
  return o;
}

EvalResult evaluate(const Dataset& data, int robot, Identities identities, const EvalOptions& options) {
  const auto wall0 = std::chrono::steady_clock::now();
  const RobotLog& log = data.robots.at(static_cast<std::size_t>(robot - 1));
  EvalResult result;
  result.robot = robot;
  result.identities = identities;

  // The global map: every landmark its own class, or all of them one class.
  LandmarkMap map;
  std::map<int, ClassId> class_of_subject;
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (const auto& l : data.landmarks) {
    const std::string cls = identities == Identities::known ? fmt::format("landmark{}", l.subject) : "tube";
    map.add(static_cast<std::uint32_t>(l.subject), cls, l.x, l.y, 0.0, 0.0, 0.0,
            std::max(options.map_sigma_xy_m, std::max(l.sx, l.sy)));
    class_of_subject[l.subject] = *map.find_class(cls);
    xmin = std::min(xmin, l.x);
    xmax = std::max(xmax, l.x);
    ymin = std::min(ymin, l.y);
    ymax = std::max(ymax, l.y);
  }
  ParticleFilter filter(map, options.filter);
  AreaOfInterest arena{xmin - options.arena_margin_m, xmax + options.arena_margin_m, ymin - options.arena_margin_m,
                       ymax + options.arena_margin_m};

  const auto& odo = log.odometry;
  const auto& meas = log.measurements;
  if (odo.empty()) throw InputError(fmt::format("robot {} has no odometry", robot));
  const double t_start = odo.front().t;
  const double t_end = std::min(odo.back().t, t_start + options.duration_s);
  filter.initialize_uniform(arena);

  // Odometry: each record's command holds until the next (gaps included), delayed by the
  // commands' lead (the library's OdometryInput; the same as a board component uses).
  OdometryInputOptions odometry_options;
  odometry_options.command_delay_s = options.odometry_delay_s;
  odometry_options.max_step_s = options.max_predict_step_s;
  OdometryInput odometry(odometry_options);
  std::size_t next_odo = 0;
  std::vector<double> errors;
  std::vector<double> heading_errors;
  bool converged = false;
  std::ofstream trace;
  if (!options.trace_path.empty()) {
    trace.open(options.trace_path);
    trace << "t,error_m,heading_error_rad,mode,x,y,theta,gt_x,gt_y,gt_theta,omega_scale,spread_m,observations\n";
  }
  std::size_t last_observations = 0;
  auto record = [&](double t) {
    if (!converged) return;
    const auto g = interpolate(log.ground_truth, t, options.max_ground_truth_gap_s);
    if (!g.ok) return;
    const auto e = filter.estimate();
    errors.push_back(std::hypot(e.pose.x - g.x, e.pose.y - g.y));
    heading_errors.push_back(wrap_angle(e.pose.theta - g.theta));
    if (trace.is_open()) {
      trace << fmt::format("{:.3f},{:.4f},{:.4f},{},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{}\n", t - t_start,
                           errors.back(), heading_errors.back(), static_cast<int>(e.mode), e.pose.x, e.pose.y,
                           e.pose.theta, g.x, g.y, g.theta, e.omega_scale, filter.summary().spread_xy_m,
                           last_observations);
      last_observations = 0;
    }
  };
  // Feeds the odometry records up to t (those that take effect by then) and moves the filter to t,
  // recording the estimate after every full integration step.
  auto advance_to = [&](double t) {
    while (next_odo < odo.size() && odo[next_odo].t <= t) {
      odometry.add(odo[next_odo].t, odo[next_odo].v, odo[next_odo].omega);
      ++next_odo;
    }
    odometry.advance_to(t, filter, record);
  };

  std::size_t m = 0;
  LocalLandmarkMap local;
  while (m < meas.size() && meas[m].t <= t_end) {
    const double t = meas[m].t;
    local.clear();
    for (; m < meas.size() && meas[m].t - t <= options.group_window_s; ++m) {
      const auto& s = meas[m];
      const auto sub = data.subject_of_barcode.find(s.barcode);
      if (sub == data.subject_of_barcode.end() || sub->second <= 5) {
        ++result.ignored_sightings;
        continue;
      }
      const auto cls = class_of_subject.find(sub->second);
      if (cls == class_of_subject.end()) {
        ++result.ignored_sightings;
        continue;
      }
      local.push_back(LocalLandmark::from_range_bearing(
          cls->second, s.range, s.bearing, options.sigma_range_m + options.sigma_range_per_m * s.range,
          options.sigma_bearing_rad));
    }
    const double t_seen = t - options.sighting_delay_s;
    if (t_seen < t_start) continue;
    advance_to(t_seen);
    if (local.empty()) continue;
    const auto report = filter.update(local);
    last_observations = local.size();
    if (trace.is_open() && converged) {
      const auto z = filter.likelihood().prepare(local);
      const auto g = interpolate(log.ground_truth, t_seen, options.max_ground_truth_gap_s);
      const auto e = filter.estimate();
      if (g.ok)
        trace << fmt::format("LL,{:.3f},{:.4f},{:.4f}\n", t_seen - t_start,
                             filter.likelihood().log_likelihood(z, e.pose.x, e.pose.y, e.pose.theta),
                             filter.likelihood().log_likelihood(z, g.x, g.y, g.theta));
    }
    ++result.local_maps;
    if (report.converged && !converged) {
      converged = true;
      result.converged = true;
      result.convergence_time_s = t_seen - t_start;
      const auto g = interpolate(log.ground_truth, t_seen, options.max_ground_truth_gap_s);
      const auto e = filter.estimate();
      result.error_at_convergence_m = g.ok ? std::hypot(e.pose.x - g.x, e.pose.y - g.y) : -1.0;
    }
    record(t_seen);
  }
  advance_to(t_end);

  result.samples = errors.size();
  if (!errors.empty()) {
    double s2 = 0.0, h2 = 0.0;
    for (double e : errors) s2 += e * e;
    for (double e : heading_errors) h2 += e * e;
    result.rmse_m = std::sqrt(s2 / static_cast<double>(errors.size()));
    result.heading_rmse_rad = std::sqrt(h2 / static_cast<double>(errors.size()));
    std::vector<double> sorted = errors;
    std::sort(sorted.begin(), sorted.end());
    result.median_m = sorted[sorted.size() / 2];
    result.p95_m = sorted[std::min(sorted.size() - 1, static_cast<std::size_t>(0.95 * static_cast<double>(sorted.size())))];
    result.max_m = sorted.back();
    result.final_error_m = errors.back();
  }
  result.summary = filter.summary();
  result.runtime_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return result;
}

}  // namespace vtb::localization::mrclam
