#include "vtb/errors/fit_noise.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "vtb/core/error.hpp"

namespace vtb::errors {

using nlohmann::json;

void FitNoiseOptions::validate() const {
  if (scan_topic.empty() || odometry_topic.empty()) throw InputError("fit-noise: topic names must not be empty");
  if (!(min_still_s > 0.0)) throw InputError("fit-noise: --min-still-s must be positive");
  if (!(max_speed_mps >= 0.0) || !(max_yaw_rate_radps >= 0.0) || !(max_pose_change_m >= 0.0) ||
      !(max_heading_change_rad >= 0.0) || !(edge_margin_s >= 0.0)) {
    throw InputError("fit-noise: thresholds and margins must be >= 0");
  }
  if (min_scans < 2) throw InputError("fit-noise: min_scans must be >= 2");
  if (min_returns < 2) throw InputError("fit-noise: min_returns must be >= 2");
  if (!(trim_k > 0.0)) throw InputError("fit-noise: trim_k must be positive");
  if (range_bin_edges_m.empty() || !std::is_sorted(range_bin_edges_m.begin(), range_bin_edges_m.end()) ||
      !(range_bin_edges_m.front() > 0.0)) {
    throw InputError("fit-noise: range bin edges must be positive and increasing");
  }
}

std::vector<StillStretch> find_still_stretches(const std::vector<std::pair<TimeNs, Odometry>>& odometry,
                                               const FitNoiseOptions& options) {
  std::vector<StillStretch> out;
  const auto still = [&](const Odometry& o) {
    return std::abs(o.linear_velocity_mps) <= options.max_speed_mps &&
           std::abs(o.angular_velocity_radps) <= options.max_yaw_rate_radps;
  };
  std::size_t i = 0;
  while (i < odometry.size()) {
    if (!still(odometry[i].second)) {
      ++i;
      continue;
    }
    const Pose2 anchor = odometry[i].second.pose;
    std::size_t j = i + 1;
    while (j < odometry.size()) {
      const Odometry& o = odometry[j].second;
      if (!still(o)) break;
      if (std::hypot(o.pose.x - anchor.x, o.pose.y - anchor.y) > options.max_pose_change_m) break;
      if (std::abs(wrap_angle(o.pose.theta - anchor.theta)) > options.max_heading_change_rad) break;
      ++j;
    }
    StillStretch s;
    s.start = odometry[i].first;
    s.end = odometry[j - 1].first;
    s.odometry_samples = j - i;
    if (s.duration_s() >= options.min_still_s) out.push_back(s);
    i = j;
  }
  return out;
}

namespace {

struct Accumulator {
  std::vector<float> residuals;  // reading - beam median
  double sum_squares_about_mean = 0.0;
  std::uint64_t dof = 0;
  std::uint64_t beams = 0;
  double skew_sum = 0.0;  // Σ (mean - median) over beams

  NoiseStatistics finish(double resolution_m, double trim_k) {
    NoiseStatistics s;
    s.residuals = residuals.size();
    s.beams = beams;
    if (residuals.empty()) return s;
    const double q = resolution_m;
    // MAD: for quantized readings (most residuals exactly 0) the plain median of |residual| is
    // degenerate, so it is taken from the grouped distribution (each value spread uniformly over
    // its quantization bin) and Sheppard's correction q²/12 is removed from the variance.
    std::vector<float> abs_res(residuals.size());
    std::transform(residuals.begin(), residuals.end(), abs_res.begin(), [](float r) { return std::abs(r); });
    double mad = 0.0;
    if (q > 0.0) {
      std::map<long long, std::uint64_t> groups;
      for (float r : abs_res) ++groups[std::llround(static_cast<double>(r) / q)];
      const double half = 0.5 * static_cast<double>(abs_res.size());
      double below = 0.0;
      for (const auto& [k, n] : groups) {
        const double lo = std::max(0.0, (static_cast<double>(k) - 0.5) * q);
        const double hi = (static_cast<double>(k) + 0.5) * q;
        if (below + static_cast<double>(n) >= half) {
          mad = lo + (half - below) / static_cast<double>(n) * (hi - lo);
          break;
        }
        below += static_cast<double>(n);
      }
    } else {
      auto mid = abs_res.begin() + static_cast<std::ptrdiff_t>(abs_res.size() / 2);
      std::nth_element(abs_res.begin(), mid, abs_res.end());
      mad = static_cast<double>(*mid);
    }
    const double sheppard = q * q / 12.0;
    s.sigma_mad_uncorrected_m = 1.4826 * mad;
    s.sigma_mad_m = std::sqrt(std::max(0.0, s.sigma_mad_uncorrected_m * s.sigma_mad_uncorrected_m - sheppard));
    s.sigma_m = dof > 0 ? std::sqrt(sum_squares_about_mean / static_cast<double>(dof)) : 0.0;
    const double limit = std::max(trim_k * s.sigma_mad_uncorrected_m, 3.0 * q) + 1e-6;
    double sq = 0.0;
    std::uint64_t kept = 0;
    for (float r : residuals) {
      if (std::abs(static_cast<double>(r)) <= limit) {
        sq += static_cast<double>(r) * static_cast<double>(r);
        ++kept;
      }
    }
    s.sigma_trimmed_uncorrected_m = kept > 0 ? std::sqrt(sq / static_cast<double>(kept)) : 0.0;
    s.sigma_trimmed_m =
        std::sqrt(std::max(0.0, s.sigma_trimmed_uncorrected_m * s.sigma_trimmed_uncorrected_m - sheppard));
    s.trimmed_fraction = 1.0 - static_cast<double>(kept) / static_cast<double>(residuals.size());
    s.mean_minus_median_m = beams > 0 ? skew_sum / static_cast<double>(beams) : 0.0;
    return s;
  }
};

double median_of_sorted(const std::vector<float>& v) {
  const std::size_t n = v.size();
  return n % 2 == 1 ? static_cast<double>(v[n / 2])
                    : 0.5 * (static_cast<double>(v[n / 2 - 1]) + static_cast<double>(v[n / 2]));
}

json stats_json(const NoiseStatistics& s) {
  return json{{"residuals", s.residuals},          {"beams", s.beams},
              {"sigma_mad_m", s.sigma_mad_m},      {"sigma_m", s.sigma_m},
              {"sigma_trimmed_m", s.sigma_trimmed_m}, {"trimmed_fraction", s.trimmed_fraction},
              {"sigma_mad_uncorrected_m", s.sigma_mad_uncorrected_m},
              {"sigma_trimmed_uncorrected_m", s.sigma_trimmed_uncorrected_m},
              {"mean_minus_median_m", s.mean_minus_median_m}};
}

}  // namespace

NoiseFit fit_static_scans(const std::vector<StaticScans>& stretches, const FitNoiseOptions& options) {
  options.validate();
  NoiseFit fit;
  const auto& edges = options.range_bin_edges_m;
  Accumulator all;
  std::vector<Accumulator> bins(edges.size());
  std::uint64_t mostly_return_readings = 0;
  std::uint64_t missing = 0;
  std::uint64_t mostly_empty_readings = 0;
  std::uint64_t spurious = 0;
  std::uint64_t beam_series = 0;
  std::uint64_t flipping = 0;
  double resolution = std::numeric_limits<double>::infinity();
  std::vector<float> values;

  for (const StaticScans& scans : stretches) {
    if (scans.size() < options.min_scans) continue;
    const std::size_t beams = scans.front().size();
    const std::size_t n_scans = scans.size();
    fit.scans_used += n_scans;
    ++fit.stretches_used;
    for (std::size_t b = 0; b < beams; ++b) {
      values.clear();
      for (const auto& scan : scans) {
        if (b < scan.size() && std::isfinite(scan[b])) values.push_back(scan[b]);
      }
      const std::size_t k = values.size();
      fit.readings += n_scans;
      ++beam_series;
      if (k > 0 && k < n_scans) ++flipping;
      if (2 * k >= n_scans) {
        mostly_return_readings += n_scans;
        missing += n_scans - k;
      } else {
        mostly_empty_readings += n_scans;
        spurious += k;
      }
      if (k < options.min_returns) continue;
      std::sort(values.begin(), values.end());
      for (std::size_t i = 1; i < k; ++i) {
        const double step = static_cast<double>(values[i] - values[i - 1]);
        if (step > 1e-5) resolution = std::min(resolution, step);
      }
      const double median = median_of_sorted(values);
      double mean = 0.0;
      for (float v : values) mean += static_cast<double>(v);
      mean /= static_cast<double>(k);
      double sq = 0.0;
      for (float v : values) sq += (static_cast<double>(v) - mean) * (static_cast<double>(v) - mean);
      const auto bin_it = std::lower_bound(edges.begin(), edges.end(), median, std::less_equal<>());
      Accumulator* targets[2] = {&all, bin_it == edges.end() ? nullptr : &bins[static_cast<std::size_t>(bin_it - edges.begin())]};
      for (Accumulator* acc : targets) {
        if (acc == nullptr) continue;
        for (float v : values) acc->residuals.push_back(static_cast<float>(static_cast<double>(v) - median));
        acc->sum_squares_about_mean += sq;
        acc->dof += k - 1;
        ++acc->beams;
        acc->skew_sum += mean - median;
      }
    }
  }
  fit.resolution_m = std::isfinite(resolution) ? resolution : 0.0;
  fit.overall = all.finish(fit.resolution_m, options.trim_k);
  for (std::size_t i = 0; i < edges.size(); ++i) {
    RangeBinNoise bin;
    bin.range_min_m = i == 0 ? 0.0 : edges[i - 1];
    bin.range_max_m = edges[i];
    bin.stats = bins[i].finish(fit.resolution_m, options.trim_k);
    fit.bins.push_back(bin);
  }
  const auto ratio = [](std::uint64_t a, std::uint64_t b) { return b == 0 ? 0.0 : static_cast<double>(a) / static_cast<double>(b); };
  fit.dropout_rate = ratio(missing, mostly_return_readings);
  fit.spurious_return_rate = ratio(spurious, mostly_empty_readings);
  fit.flipping_beam_fraction = ratio(flipping, beam_series);
  return fit;
}

NoiseFit fit_range_noise(record::RecordingReader& reader, const FitNoiseOptions& options) {
  options.validate();
  for (const auto& [topic, type] : {std::pair{options.scan_topic, "vtb.LaserScan"}, std::pair{options.odometry_topic, "vtb.Odometry"}}) {
    const auto index = reader.find_topic(topic);
    if (!index) throw InputError(fmt::format("fit-noise: the recording has no topic '{}'", topic));
    if (reader.topics()[*index].schema_name != type) {
      throw InputError(fmt::format("fit-noise: topic '{}' carries {}, not {}", topic, reader.topics()[*index].schema_name, type));
    }
  }
  std::vector<std::pair<TimeNs, Odometry>> odometry;
  {
    auto cursor = reader.samples({options.odometry_topic});
    while (auto s = cursor.next()) {
      odometry.emplace_back(s->sample.stamp, *static_cast<const Odometry*>(s->sample.payload.get()));
    }
  }
  std::vector<StillStretch> stretches = find_still_stretches(odometry, options);
  const auto margin = seconds_to_ns(options.edge_margin_s);
  std::vector<StaticScans> scans(stretches.size());
  std::size_t scans_total = 0;
  {
    auto cursor = reader.samples({options.scan_topic});
    std::size_t k = 0;  // stretches and scans are both in time order
    while (auto s = cursor.next()) {
      ++scans_total;
      const TimeNs t = s->sample.stamp;
      while (k < stretches.size() && t > stretches[k].end - margin) ++k;
      if (k == stretches.size()) continue;
      if (t < stretches[k].start + margin) continue;
      const auto& scan = *static_cast<const LaserScan*>(s->sample.payload.get());
      if (!scans[k].empty() && scans[k].front().size() != scan.size()) continue;
      scans[k].push_back(scan.range_m);
    }
  }
  NoiseFit fit = fit_static_scans(scans, options);
  fit.scans_total = scans_total;
  fit.odometry_samples = odometry.size();
  for (std::size_t i = 0; i < stretches.size(); ++i) {
    stretches[i].scans = scans[i].size() >= options.min_scans ? scans[i].size() : 0;
    if (stretches[i].scans > 0) fit.still_time_s += stretches[i].duration_s();
  }
  fit.stretches = std::move(stretches);
  if (fit.stretches_used == 0) {
    throw InputError(fmt::format("fit-noise: no still stretch of at least {} s with {} scans or more ({} stretches found, "
                                 "{} odometry samples, {} scans)",
                                 options.min_still_s, options.min_scans, fit.stretches.size(), fit.odometry_samples,
                                 fit.scans_total),
                     std::nullopt, "try a smaller --min-still-s");
  }
  return fit;
}

json NoiseFit::to_json() const {
  json bins_json = json::array();
  for (const auto& b : bins) {
    json j = stats_json(b.stats);
    j["range_min_m"] = b.range_min_m;
    j["range_max_m"] = b.range_max_m;
    bins_json.push_back(std::move(j));
  }
  json stretch_json = json::array();
  for (const auto& s : stretches) {
    stretch_json.push_back({{"start_s", ns_to_seconds(s.start)},
                            {"duration_s", s.duration_s()},
                            {"odometry_samples", s.odometry_samples},
                            {"scans", s.scans}});
  }
  return json{{"stretches_found", stretches.size()},
              {"stretches_used", stretches_used},
              {"still_time_s", still_time_s},
              {"scans_total", scans_total},
              {"scans_used", scans_used},
              {"odometry_samples", odometry_samples},
              {"readings", readings},
              {"resolution_m", resolution_m},
              {"range_noise", stats_json(overall)},
              {"bias", {{"identifiable", false},
                        {"note", "static scans have no true range; mean_minus_median_m is a skew indicator, not a bias"},
                        {"mean_minus_median_m", overall.mean_minus_median_m}}},
              {"dropout_rate", dropout_rate},
              {"spurious_return_rate", spurious_return_rate},
              {"flipping_beam_fraction", flipping_beam_fraction},
              {"range_bins", bins_json},
              {"stretches", stretch_json}};
}

std::string NoiseFit::report() const {
  std::string text = fmt::format(
      "still stretches: {} found, {} used ({:.1f} s); scans: {} of {} used; {} beam readings\n", stretches.size(),
      stretches_used, still_time_s, scans_used, scans_total, readings);
  text += fmt::format("range noise: sigma_MAD {:.4f} m, sigma {:.4f} m, sigma_trimmed {:.4f} m ({:.2f} % trimmed); "
                      "{} residuals from {} beam series; quantization step {:.4f} m\n",
                      overall.sigma_mad_m, overall.sigma_m, overall.sigma_trimmed_m, 100.0 * overall.trimmed_fraction,
                      overall.residuals, overall.beams, resolution_m);
  text += fmt::format("bias: not identifiable from static scans; skew mean - median {:+.4f} m\n",
                      overall.mean_minus_median_m);
  text += fmt::format("dropout rate {:.4f} (missing readings of returning beams); spurious returns {:.4f}; "
                      "flipping beams {:.4f}\n",
                      dropout_rate, spurious_return_rate, flipping_beam_fraction);
  text += "  range bin [m]    residuals  sigma_MAD  sigma    sigma_trim  mean-median\n";
  for (const auto& b : bins) {
    if (b.stats.residuals == 0) continue;
    text += fmt::format("  {:>5.1f} .. {:<5.1f} {:>10} {:>9.4f} {:>8.4f} {:>10.4f} {:>+11.4f}\n", b.range_min_m,
                        b.range_max_m, b.stats.residuals, b.stats.sigma_mad_m, b.stats.sigma_m, b.stats.sigma_trimmed_m,
                        b.stats.mean_minus_median_m);
  }
  return text;
}

}  // namespace vtb::errors
