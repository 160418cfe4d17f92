// mrclam_eval: runs the Visual GPS particle filter on the UTIAS MRCLAM dataset (robots 1-5),
// with landmark identities known (every landmark its own class) and hidden (one class), from a
// global initialization over the arena, and prints a Markdown table of the errors against the
// Vicon ground truth after the first convergence.
//
//   mrclam_eval [--data DIR] [--robots 1,2,3,4,5] [--mode known|hidden|both] [--duration S]
//               [--threads N] [--seed S] [--global N] [--tracking N] [--calibrate]
//               [--trace FILE.csv] [--set name=value ...]
// --calibrate prints sensor / odometry statistics against the ground truth (used to choose the
// noise parameters in tuned_options()); --trace writes every evaluated estimate (and "LL" rows:
// log-likelihood of each local map at the estimate and at the ground truth); --set overrides one
// option for tuning runs (names in set_option()).

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <tbb/global_control.h>

#include "mrclam.hpp"
#include "vtb/core/error.hpp"

using namespace vtb;
using namespace vtb::localization;

namespace {

void calibrate(const mrclam::Dataset& d) {
  // Residuals of the sightings against the ground truth: range and bearing per landmark.
  std::map<int, std::pair<double, double>> landmark_xy;
  for (const auto& l : d.landmarks) landmark_xy[l.subject] = {l.x, l.y};
  fmt::print("| robot | subject | n | range bias | range sd | bearing bias | bearing sd |\n|---|---|---|---|---|---|---|\n");
  for (int r = 1; r <= 5; ++r) {
    const auto& log = d.robots[static_cast<std::size_t>(r - 1)];
    std::map<int, std::vector<std::pair<double, double>>> res;
    std::size_t g = 0;
    for (const auto& m : log.measurements) {
      const auto sub = d.subject_of_barcode.find(m.barcode);
      if (sub == d.subject_of_barcode.end() || sub->second <= 5) continue;
      while (g + 1 < log.ground_truth.size() && log.ground_truth[g + 1].t < m.t) ++g;
      if (g + 1 >= log.ground_truth.size()) break;
      const auto& a = log.ground_truth[g];
      const auto& b = log.ground_truth[g + 1];
      if (b.t - a.t > 0.3) continue;
      const double f = (m.t - a.t) / (b.t - a.t);
      const double x = a.x + f * (b.x - a.x), y = a.y + f * (b.y - a.y);
      const double th = a.theta + f * wrap_angle(b.theta - a.theta);
      const auto [lx, ly] = landmark_xy[sub->second];
      const double range = std::hypot(lx - x, ly - y);
      const double bearing = wrap_angle(std::atan2(ly - y, lx - x) - th);
      res[sub->second].push_back({m.range - range, wrap_angle(m.bearing - bearing)});
    }
    for (auto& [s, v] : res) {
      auto median = [](std::vector<double> x) {
        std::sort(x.begin(), x.end());
        return x[x.size() / 2];
      };
      std::vector<double> dr, db;
      for (auto [a, b] : v) {
        dr.push_back(a);
        db.push_back(b);
      }
      const double mr = median(dr), mb = median(db);
      std::vector<double> ar, ab;
      for (double x : dr) ar.push_back(std::abs(x - mr));
      for (double x : db) ab.push_back(std::abs(x - mb));
      fmt::print("| {} | {} | {} | {:.3f} | {:.3f} | {:.4f} | {:.4f} |\n", r, s, v.size(), mr, 1.4826 * median(ar), mb,
                 1.4826 * median(ab));
    }
  }
  // Sensor offset and range scale: residual p_true - p_measured in the robot frame; robust
  // (median) per robot, and a range-scale fit r_true = a + b r_meas.
  fmt::print("\n| robot | median dx | median dy | range fit a | range fit b | n |\n|---|---|---|---|---|---|\n");
  for (int r = 1; r <= 5; ++r) {
    const auto& log = d.robots[static_cast<std::size_t>(r - 1)];
    std::vector<double> dxs, dys;
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int n = 0;
    std::size_t g = 0;
    for (const auto& m : log.measurements) {
      const auto sub = d.subject_of_barcode.find(m.barcode);
      if (sub == d.subject_of_barcode.end() || sub->second <= 5) continue;
      while (g + 1 < log.ground_truth.size() && log.ground_truth[g + 1].t < m.t) ++g;
      if (g + 1 >= log.ground_truth.size()) break;
      const auto& a = log.ground_truth[g];
      const auto& b = log.ground_truth[g + 1];
      if (b.t - a.t > 0.3) continue;
      const double f = (m.t - a.t) / (b.t - a.t);
      const Pose2 pose{a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), a.theta + f * wrap_angle(b.theta - a.theta)};
      const auto [lx, ly] = landmark_xy[sub->second];
      const Vec2 p_true = pose.inverse() * Vec2(lx, ly);
      const Vec2 p_meas(m.range * std::cos(m.bearing), m.range * std::sin(m.bearing));
      if (std::abs(p_true.norm() - m.range) > 0.5) continue;  // outliers
      dxs.push_back(p_true.x() - p_meas.x());
      dys.push_back(p_true.y() - p_meas.y());
      const double rt = p_true.norm();
      sx += m.range; sy += rt; sxx += m.range * m.range; sxy += m.range * rt; ++n;
    }
    auto median = [](std::vector<double> x) {
      std::sort(x.begin(), x.end());
      return x[x.size() / 2];
    };
    const double bfit = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    const double afit = (sy - bfit * sx) / n;
    fmt::print("| {} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {} |\n", r, median(dxs), median(dys), afit, bfit, n);
  }
  // Measurement delay: bearing residual while turning, measurement time shifted by tau.
  fmt::print("\n| robot | tau [s] -> median |bearing residual| while turning [rad] |\n|---|---|\n");
  for (int r = 1; r <= 5; ++r) {
    const auto& log = d.robots[static_cast<std::size_t>(r - 1)];
    auto gt_at = [&](double t) {
      auto it = std::lower_bound(log.ground_truth.begin(), log.ground_truth.end(), t,
                                 [](const mrclam::GroundTruthRecord& g, double v) { return g.t < v; });
      if (it == log.ground_truth.begin()) ++it;
      if (it == log.ground_truth.end()) --it;
      const auto& b = *it;
      const auto& a = *(it - 1);
      const double f = std::clamp((t - a.t) / std::max(1e-9, b.t - a.t), 0.0, 1.0);
      return Pose2{a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), a.theta + f * wrap_angle(b.theta - a.theta)};
    };
    std::string line;
    for (double tau = -0.3; tau <= 0.31; tau += 0.05) {
      std::vector<double> res;
      for (const auto& m : log.measurements) {
        const auto sub = d.subject_of_barcode.find(m.barcode);
        if (sub == d.subject_of_barcode.end() || sub->second <= 5) continue;
        const Pose2 p0 = gt_at(m.t - 0.2), p1 = gt_at(m.t + 0.2);
        if (std::abs(wrap_angle(p1.theta - p0.theta)) / 0.4 < 0.2) continue;  // turning only
        const Pose2 p = gt_at(m.t - tau);
        const auto [lx, ly] = landmark_xy[sub->second];
        res.push_back(std::abs(wrap_angle(m.bearing - wrap_angle(std::atan2(ly - p.y, lx - p.x) - p.theta))));
      }
      std::sort(res.begin(), res.end());
      line += fmt::format(" {:.2f}:{:.4f}", tau, res.empty() ? 0.0 : res[res.size() / 2]);
    }
    fmt::print("| {} |{} |\n", r, line);
  }
  // Motion noise: odometry increments (delayed 0.25 s) vs ground truth over 1 s windows.
  fmt::print("\n| robot | windows | E[eh^2]/E|turn| | E[eh^2]/E[dist] (straight) | E[ef^2]/E[dist] | E[el^2]/E[dist] | still: E[exy^2] E[eh^2] |\n|---|---|---|---|---|---|---|\n");
  for (int r = 1; r <= 5; ++r) {
    const auto& log = d.robots[static_cast<std::size_t>(r - 1)];
    const double delay = 0.25;
    auto gt_at = [&](double t) {
      auto it = std::lower_bound(log.ground_truth.begin(), log.ground_truth.end(), t,
                                 [](const mrclam::GroundTruthRecord& g, double v) { return g.t < v; });
      if (it == log.ground_truth.begin()) ++it;
      if (it == log.ground_truth.end()) --it;
      const auto& b = *it;
      const auto& a = *(it - 1);
      const double f = std::clamp((t - a.t) / std::max(1e-9, b.t - a.t), 0.0, 1.0);
      return Pose2{a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), a.theta + f * wrap_angle(b.theta - a.theta)};
    };
    double eh_turn = 0, turn_sum = 0, eh_str = 0, dist_str = 0, ef = 0, el = 0, dist_all = 0, still_xy = 0, still_h = 0;
    int windows = 0, still_n = 0;
    std::size_t k = 0;
    for (double t = log.odometry.front().t + 5; t + 1 < log.odometry.back().t; t += 1.0) {
      // Integrate odometry over [t - delay, t + 1 - delay].
      Pose2 inc;
      while (k + 1 < log.odometry.size() && log.odometry[k + 1].t <= t - delay) ++k;
      double tc = t - delay;
      std::size_t j = k;
      while (tc < t + 1 - delay && j < log.odometry.size()) {
        const double next = (j + 1 < log.odometry.size()) ? std::min(t + 1 - delay, log.odometry[j + 1].t) : t + 1 - delay;
        const double dt = next - tc;
        inc = inc * Pose2{log.odometry[j].v * dt, 0.0, log.odometry[j].omega * dt};
        tc = next;
        ++j;
      }
      const Pose2 g = gt_at(t).inverse() * gt_at(t + 1);
      const double dist = std::hypot(inc.x, inc.y), turn = std::abs(inc.theta);
      const double eh = wrap_angle(g.theta - inc.theta);
      const double efw = g.x - inc.x, elt = g.y - inc.y;
      ++windows;
      if (dist < 0.005 && turn < 0.005) {
        still_xy += efw * efw + elt * elt;
        still_h += eh * eh;
        ++still_n;
        continue;
      }
      if (turn > 0.05) {
        eh_turn += eh * eh;
        turn_sum += turn;
      } else {
        eh_str += eh * eh;
        dist_str += dist;
      }
      ef += efw * efw;
      el += elt * elt;
      dist_all += dist;
    }
    fmt::print("| {} | {} | {:.4f} | {:.4f} | {:.4f} | {:.4f} | {:.2e} {:.2e} |\n", r, windows, eh_turn / turn_sum,
               eh_str / dist_str, ef / dist_all, el / dist_all, still_xy / std::max(1, still_n), still_h / std::max(1, still_n));
  }
  // Odometry delay: heading change over 1 s windows, odometry shifted by tau.
  fmt::print("\n| robot | tau [s] -> rms heading-change error over 1 s [rad] |\n|---|---|\n");
  for (int r = 1; r <= 5; ++r) {
    const auto& log = d.robots[static_cast<std::size_t>(r - 1)];
    auto odo_heading = [&](double t0, double t1) {  // integral of omega over [t0, t1]
      double s = 0.0;
      auto it = std::upper_bound(log.odometry.begin(), log.odometry.end(), t0,
                                 [](double v, const mrclam::OdometryRecord& o) { return v < o.t; });
      if (it == log.odometry.begin()) return 0.0;
      --it;
      double t = t0;
      while (t < t1 && it != log.odometry.end()) {
        const double next = (it + 1 != log.odometry.end()) ? std::min(t1, (it + 1)->t) : t1;
        s += it->omega * (next - t);
        t = next;
        ++it;
      }
      return s;
    };
    auto gt_heading = [&](double t) {
      auto it = std::lower_bound(log.ground_truth.begin(), log.ground_truth.end(), t,
                                 [](const mrclam::GroundTruthRecord& g, double v) { return g.t < v; });
      if (it == log.ground_truth.end()) --it;
      return it->theta;
    };
    std::string line;
    for (double tau = -0.4; tau <= 0.61; tau += 0.1) {
      double s2 = 0.0;
      int n = 0;
      for (double t = log.odometry.front().t + 5; t + 1 < log.odometry.back().t; t += 1.0) {
        const double dgt = wrap_angle(gt_heading(t + 1) - gt_heading(t));
        const double dodo = odo_heading(t - tau, t + 1 - tau);
        s2 += (dgt - dodo) * (dgt - dodo);
        ++n;
      }
      line += fmt::format(" {:.1f}:{:.4f}", tau, std::sqrt(s2 / n));
    }
    fmt::print("| {} |{} |\n", r, line);
  }
  // Odometry angular-rate scale: integrated omega vs ground-truth heading change over 2 s.
  fmt::print("\n| robot | omega scale (median) | v scale (median) |\n|---|---|---|\n");
  for (int r = 1; r <= 5; ++r) {
    const auto& log = d.robots[static_cast<std::size_t>(r - 1)];
    std::vector<double> scales, vscales;
    std::size_t g = 0;
    double t0 = log.odometry.front().t;
    double integ = 0.0, dist = 0.0;
    for (std::size_t i = 0; i + 1 < log.odometry.size(); ++i) {
      const double dt = log.odometry[i + 1].t - log.odometry[i].t;
      integ += log.odometry[i].omega * dt;
      dist += log.odometry[i].v * dt;
      const double t1 = log.odometry[i + 1].t;
      if (t1 - t0 >= 2.0) {
        auto at = [&](double t) {
          while (g + 1 < log.ground_truth.size() && log.ground_truth[g + 1].t < t) ++g;
          return log.ground_truth[g];
        };
        std::size_t g_save = g;
        const auto a = at(t0);
        const auto b = at(t1);
        g = g_save;
        double dth = 0.0;
        // Unwrapped heading change along the ground truth.
        for (std::size_t k = g; k + 1 < log.ground_truth.size() && log.ground_truth[k + 1].t <= t1; ++k)
          if (log.ground_truth[k].t >= t0) dth += wrap_angle(log.ground_truth[k + 1].theta - log.ground_truth[k].theta);
        (void)a;
        if (std::abs(integ) > 0.5) scales.push_back(dth / integ);
        const double gd = std::hypot(b.x - a.x, b.y - a.y);
        if (dist > 0.2 && std::abs(integ) < 0.1) vscales.push_back(gd / dist);
        t0 = t1;
        integ = 0.0;
        dist = 0.0;
      }
    }
    auto median = [](std::vector<double> x) {
      if (x.empty()) return std::nan("");
      std::sort(x.begin(), x.end());
      return x[x.size() / 2];
    };
    fmt::print("| {} | {:.4f} ({}) | {:.4f} ({}) |\n", r, median(scales), scales.size(), median(vscales), vscales.size());
  }
}

// --set name=value for tuning runs.
void set_option(mrclam::EvalOptions& o, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos) throw InputError(fmt::format("--set {}: expected name=value", assignment));
  const std::string name = assignment.substr(0, eq);
  const double v = std::stod(assignment.substr(eq + 1));
  auto& f = o.filter;
  std::map<std::string, double*> fields = {
      {"sigma_range", &o.sigma_range_m}, {"sigma_range_per_m", &o.sigma_range_per_m},
      {"sigma_bearing", &o.sigma_bearing_rad}, {"map_sigma", &o.map_sigma_xy_m},
      {"arena_margin", &o.arena_margin_m}, {"odometry_delay", &o.odometry_delay_s}, {"sighting_delay", &o.sighting_delay_s}, {"max_predict_step", &o.max_predict_step_s},
      {"clutter_probability", &f.likelihood.clutter_probability},
      {"clutter_density", &f.likelihood.clutter_density_per_m2}, {"gate_sigma", &f.likelihood.gate_sigma},
      {"wide_weight", &f.likelihood.wide_weight}, {"wide_inflation", &f.likelihood.wide_inflation},
      {"forward_var_per_m", &f.motion.forward_var_per_m}, {"forward_var_per_rad", &f.motion.forward_var_per_rad},
      {"lateral_var_per_m", &f.motion.lateral_var_per_m}, {"heading_var_per_rad", &f.motion.heading_var_per_rad},
      {"heading_var_per_m", &f.motion.heading_var_per_m}, {"xy_var_per_s", &f.motion.xy_var_per_s},
      {"heading_var_per_s", &f.motion.heading_var_per_s}, {"omega_scale_mean", &f.omega_scale_mean},
      {"omega_scale_sigma", &f.omega_scale_sigma}, {"omega_scale_walk", &f.omega_scale_walk_per_sqrt_s},
      {"threshold_start", &f.threshold_start}, {"threshold_end", &f.threshold_end},
      {"threshold_decay", &f.threshold_decay}, {"regenerate_spread_fraction", &f.regenerate_spread_fraction},
      {"regenerate_sigma_xy_min", &f.regenerate_sigma_xy_min_m}, {"regenerate_sigma_xy_max", &f.regenerate_sigma_xy_max_m},
      {"regenerate_sigma_heading_min", &f.regenerate_sigma_heading_min_rad},
      {"regenerate_sigma_heading_max", &f.regenerate_sigma_heading_max_rad},
      {"convergence_spread_xy", &f.convergence_spread_xy_m},
      {"convergence_spread_heading", &f.convergence_spread_heading_rad},
      {"resample_ess_fraction", &f.resample_ess_fraction}, {"roughening_xy", &f.roughening_sigma_xy_m},
      {"roughening_heading", &f.roughening_sigma_heading_rad}, {"kidnap_min_quality", &f.kidnap.min_quality},
      {"kidnap_drop", &f.kidnap.drop}, {"quality_fast_rate", &f.kidnap.quality_fast_rate},
      {"quality_slow_rate", &f.kidnap.quality_slow_rate}, {"range_bias_gain", &f.range_bias.gain},
      {"range_bias_max", &f.range_bias.max_abs_m}, {"range_bias_spread", &f.range_bias.max_spread_m},
      {"range_bias_residual", &f.range_bias.max_residual_m}, {"range_bias_ratio", &f.range_bias.min_ratio},
      {"ambiguity_tolerance", &f.ambiguity.match_tolerance_m}, {"ambiguity_fraction", &f.ambiguity.min_matched_fraction},
      {"ambiguity_margin", &f.ambiguity.switch_margin}, {"ambiguity_forgetting", &f.ambiguity.forgetting},
      {"omega_cal_turn", &f.turn_rate_calibration.min_turn_rad},
      {"omega_cal_interval", &f.turn_rate_calibration.max_interval_s},
      {"omega_cal_spread", &f.turn_rate_calibration.max_heading_spread_rad},
      {"omega_cal_sigma", &f.turn_rate_calibration.measurement_sigma_rad},
      {"omega_cal_prior_scale", &f.turn_rate_calibration.prior_scale_sigma},
      {"omega_cal_prior_bias", &f.turn_rate_calibration.prior_bias_sigma_radps},
      {"omega_cal_forgetting", &f.turn_rate_calibration.forgetting},
      {"ambiguity_grid_m", &f.ambiguity.grid_step_m}, {"ambiguity_grid_rad", &f.ambiguity.grid_step_rad}};
  if (name == "ambiguity") {
    f.ambiguity.check = v != 0.0;
  } else if (name == "range_bias") {
    f.range_bias.estimate = v != 0.0;
  } else if (name == "shadow_particles") {
    f.ambiguity.shadow_particles = static_cast<std::size_t>(v);
  } else if (name == "omega_calibration") {
    f.turn_rate_calibration.estimate = v != 0.0;
  } else if (name == "estimate_omega_scale") {
    f.estimate_omega_scale = v != 0.0;
  } else if (name == "kidnap_detection") {
    f.kidnap.detection = v != 0.0;
  } else if (name == "kidnap_patience") {
    f.kidnap.patience = static_cast<std::size_t>(v);
  } else if (name == "min_global_iterations") {
    f.min_global_iterations = static_cast<std::size_t>(v);
  } else if (auto it = fields.find(name); it != fields.end()) {
    *it->second = v;
  } else {
    throw InputError(fmt::format("--set: unknown option '{}'", name));
  }
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::filesystem::path dir = mrclam::default_directory();
    std::vector<int> robots = {1, 2, 3, 4, 5};
    std::string mode = "both";
    std::optional<int> threads;
    bool do_calibrate = false;
    mrclam::EvalOptions options = mrclam::tuned_options();
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw InputError(fmt::format("{} needs a value", a));
        return argv[++i];
      };
      if (a == "--data") dir = value();
      else if (a == "--robots") {
        robots.clear();
        std::string list = value();
        for (std::size_t p = 0; p < list.size();) {
          const auto q = list.find(',', p);
          robots.push_back(std::stoi(list.substr(p, q - p)));
          if (q == std::string::npos) break;
          p = q + 1;
        }
      } else if (a == "--mode") mode = value();
      else if (a == "--duration") options.duration_s = std::stod(value());
      else if (a == "--threads") threads = std::stoi(value());
      else if (a == "--seed") options.filter.seed = std::stoull(value());
      else if (a == "--global") options.filter.global_particle_count = std::stoull(value());
      else if (a == "--tracking") options.filter.tracking_particle_count = std::stoull(value());
      else if (a == "--calibrate") do_calibrate = true;
      else if (a == "--trace") options.trace_path = value();
      else if (a == "--set") set_option(options, value());
      else if (a == "--help" || a == "-h") {
        std::puts("mrclam_eval [--data DIR] [--robots 1,2,3,4,5] [--mode known|hidden|both] [--duration S]\n"
                  "            [--threads N] [--seed S] [--global N] [--tracking N] [--calibrate]");
        return 0;
      } else {
        throw InputError(fmt::format("unknown argument '{}'", a), std::nullopt, "see --help");
      }
    }
    if (mode != "known" && mode != "hidden" && mode != "both")
      throw InputError(fmt::format("--mode {}: expected known, hidden or both", mode));
    for (int r : robots)
      if (r < 1 || r > 5) throw InputError(fmt::format("--robots: {} is not a robot (1-5)", r));
    std::optional<tbb::global_control> control;
    if (threads) control.emplace(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(*threads));

    const mrclam::Dataset data = mrclam::load(dir);
    if (do_calibrate) {
      calibrate(data);
      return 0;
    }
    std::vector<mrclam::Identities> modes;
    if (mode != "hidden") modes.push_back(mrclam::Identities::known);
    if (mode != "known") modes.push_back(mrclam::Identities::hidden);

    fmt::print("| identities | robot | RMSE [m] | median [m] | p95 [m] | max [m] | heading RMSE [rad] | converged at [s] "
               "| error at conv. [m] | samples | kidnaps | runtime [s] |\n");
    fmt::print("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (auto ident : modes) {
      for (int r : robots) {
        const auto res = mrclam::evaluate(data, r, ident, options);
        if (res.converged) {
          fmt::print("| {} | {} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.1f} | {:.3f} | {} | {} | {:.1f} |\n",
                     mrclam::to_string(ident), r, res.rmse_m, res.median_m, res.p95_m, res.max_m,
                     res.heading_rmse_rad, res.convergence_time_s, res.error_at_convergence_m, res.samples,
                     res.summary.kidnaps + res.summary.mode_switches, res.runtime_s);
        } else {
          fmt::print("| {} | {} | - | - | - | - | - | not converged | - | 0 | {} | {:.1f} |\n", mrclam::to_string(ident),
                     r, res.summary.kidnaps, res.runtime_s);
        }
        std::fflush(stdout);
      }
    }
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
