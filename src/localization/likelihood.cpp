#include "vtb/localization/likelihood.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include "vtb/core/error.hpp"

namespace vtb::localization {
namespace {
constexpr std::size_t kBlock = 256;  // particles per parallel task (fixed: deterministic split)
}

void LikelihoodOptions::validate() const {
  auto bad = [](const char* field, double value, const char* rule) {
    return InputError(fmt::format("likelihood option {} = {} (must be {})", field, value, rule));
  };
  if (!(clutter_probability > 0.0 && clutter_probability < 1.0)) throw bad("clutter_probability", clutter_probability, "in (0, 1)");
  if (!(clutter_density_per_m2 > 0.0) || !std::isfinite(clutter_density_per_m2))
    throw bad("clutter_density_per_m2", clutter_density_per_m2, "> 0");
  if (!(gate_sigma > 0.0) || !std::isfinite(gate_sigma)) throw bad("gate_sigma", gate_sigma, "> 0");
  if (!(wide_weight >= 0.0 && wide_weight < 1.0)) throw bad("wide_weight", wide_weight, "in [0, 1)");
  if (!(wide_inflation >= 1.0) || !std::isfinite(wide_inflation)) throw bad("wide_inflation", wide_inflation, ">= 1");
  if (!(map_size_sigma_fraction >= 0.0) || !std::isfinite(map_size_sigma_fraction))
    throw bad("map_size_sigma_fraction", map_size_sigma_fraction, ">= 0");
  if (!(size_sigma_min_m > 0.0) || !std::isfinite(size_sigma_min_m)) throw bad("size_sigma_min_m", size_sigma_min_m, "> 0");
}

LandmarkLikelihood::LandmarkLikelihood(const LandmarkMap& map, LikelihoodOptions options, double index_cell_size_m)
    : options_(options), index_(map, index_cell_size_m), landmark_count_(map.size()) {
  options_.validate();
  landmark_xy_.reserve(map.size());
  for (const auto& l : map.landmarks()) landmark_xy_.emplace_back(l.x, l.y);
  const double floor = options_.clutter_probability * options_.clutter_density_per_m2;
  log_floor_ = std::log(floor);
  match_scale_ = (1.0 - options_.clutter_probability) / (2.0 * std::numbers::pi * floor);
  inv_k2_ = 1.0 / (options_.wide_inflation * options_.wide_inflation);
  size_frac2_ = options_.map_size_sigma_fraction * options_.map_size_sigma_fraction;
  size_min2_ = options_.size_sigma_min_m * options_.size_sigma_min_m;
  const double reach = options_.gate_sigma * (options_.wide_weight > 0.0 ? options_.wide_inflation : 1.0);
  m2_cutoff_ = reach * reach;
}

PreparedObservations LandmarkLikelihood::prepare(std::span<const LandmarkObservation> local_map) const {
  PreparedObservations z;
  z.items.reserve(local_map.size());
  const double reach = options_.gate_sigma * (options_.wide_weight > 0.0 ? options_.wide_inflation : 1.0);
  for (const auto& o : local_map) {
    const bool finite = std::isfinite(o.x) && std::isfinite(o.y) && std::isfinite(o.cov_xx) && std::isfinite(o.cov_xy) &&
                        std::isfinite(o.cov_yy) && std::isfinite(o.diameter) && std::isfinite(o.height) &&
                        std::isfinite(o.sigma_diameter) && std::isfinite(o.sigma_height);
    const bool positive = o.cov_xx > 0.0 && o.cov_yy > 0.0 && o.cov_xx * o.cov_yy - o.cov_xy * o.cov_xy > 0.0;
    if (!finite || !positive) {
      ++z.skipped_nonfinite;
      continue;
    }
    if (o.class_id >= index_.class_count()) {
      ++z.skipped_unknown_class;
      continue;
    }
    PreparedObservations::Item it{};
    it.x = o.x;
    it.y = o.y;
    const double range = std::hypot(o.x, o.y);
    it.ux = range > 1e-9 ? o.x / range : 1.0;
    it.uy = range > 1e-9 ? o.y / range : 0.0;
    it.a = o.cov_xx;
    it.b = o.cov_xy;
    it.c = o.cov_yy;
    // Largest eigenvalue of the observation covariance plus the class's largest map variance.
    const double half_trace = 0.5 * (o.cov_xx + o.cov_yy);
    const double lambda_max = half_trace + std::sqrt(0.25 * (o.cov_xx - o.cov_yy) * (o.cov_xx - o.cov_yy) + o.cov_xy * o.cov_xy);
    const double sm = index_.max_sigma_xy(o.class_id);
    it.gate_radius_m = reach * std::sqrt(lambda_max + sm * sm);
    it.diameter = o.diameter > 0.0 ? o.diameter : 0.0;
    it.sigma_diameter2 = o.sigma_diameter * o.sigma_diameter;
    it.height = o.height > 0.0 ? o.height : 0.0;
    it.sigma_height2 = o.sigma_height * o.sigma_height;
    it.class_id = o.class_id;
    const double cs = index_.min_sigma_xy(o.class_id);
    const double v = cs * cs;
    const double det = (o.cov_xx + v) * (o.cov_yy + v) - o.cov_xy * o.cov_xy;
    it.cached_sigma_xy = cs;
    it.inv_a = (o.cov_yy + v) / det;  // inverse of [[xx + v, xy], [xy, yy + v]]
    it.inv_b = -o.cov_xy / det;
    it.inv_c = (o.cov_xx + v) / det;
    it.inv_sqrt_det = 1.0 / std::sqrt(det);
    z.items.push_back(it);
  }
  return z;
}

void LandmarkLikelihood::set_range_bias(std::vector<double> bias) {
  if (!bias.empty() && bias.size() != landmark_count_)
    throw InputError(fmt::format("range bias: {} values for {} landmarks", bias.size(), landmark_count_));
  for (double b : bias)
    if (!std::isfinite(b)) throw InputError("range bias: non-finite value");
  range_bias_ = std::move(bias);
}

double LandmarkLikelihood::best_ratio(const PreparedObservations::Item& o, double mx, double my, double c,
                                      double s, std::uint32_t* best_index) const {
  const double r2 = o.gate_radius_m * o.gate_radius_m;
  const double wide_w = options_.wide_weight;
  const double inv_k2 = inv_k2_;
  const double size_frac2 = size_frac2_;
  const double size_min2 = size_min2_;
  const double m2_cutoff = m2_cutoff_;
  double best = 0.0;
  index_.for_each_near(o.class_id, mx, my, o.gate_radius_m, [&](const LandmarkIndex::Entry& e) {
    const double dx = e.x - mx;
    const double dy = e.y - my;
    if (dx * dx + dy * dy > r2) return;
    // Residual in the robot frame, where the observation covariance lives (the map sigma is
    // isotropic, so it is the same in either frame).
    double rx = c * dx + s * dy;
    double ry = -s * dx + c * dy;
    if (!range_bias_.empty()) {  // the observation corrected to range - bias along its line of sight
      const double b = range_bias_[e.index];
      rx += b * o.ux;
      ry += b * o.uy;
    }
    double m2 = 0.0;
    double norm = 0.0;
    if (e.sigma_xy == o.cached_sigma_xy) {
      m2 = o.inv_a * rx * rx + 2.0 * o.inv_b * rx * ry + o.inv_c * ry * ry;
      norm = o.inv_sqrt_det;
    } else {
      const double v = e.sigma_xy * e.sigma_xy;
      const double sa = o.a + v;
      const double sc = o.c + v;
      const double inv_det = 1.0 / (sa * sc - o.b * o.b);
      m2 = (sc * rx * rx - 2.0 * o.b * rx * ry + sa * ry * ry) * inv_det;
      norm = std::sqrt(inv_det);
    }
    if (m2 > m2_cutoff) return;  // outside the gate in Mahalanobis terms: contributes ~0
    double size2 = 0.0;
    if (o.diameter > 0.0 && e.diameter > 0.0) {
      const double d = o.diameter - e.diameter;
      size2 += d * d / (o.sigma_diameter2 + size_frac2 * e.diameter * e.diameter + size_min2);
    }
    if (o.height > 0.0 && e.height > 0.0) {
      const double d = o.height - e.height;
      size2 += d * d / (o.sigma_height2 + size_frac2 * e.height * e.height + size_min2);
    }
    double density = std::exp(-0.5 * (m2 + size2));
    if (wide_w > 0.0) density = (1.0 - wide_w) * density + wide_w * inv_k2 * std::exp(-0.5 * (m2 * inv_k2 + size2));
    const double value = density * norm;
    if (value > best) {
      best = value;
      if (best_index) *best_index = e.index;
    }
  });
  return best * match_scale_;
}

double LandmarkLikelihood::log_likelihood(const PreparedObservations& z, double x, double y, double theta) const {
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  double log_sum = 0.0;
  double product = 1.0;
  for (const auto& o : z.items) {
    const double mx = x + c * o.x - s * o.y;
    const double my = y + s * o.x + c * o.y;
    product *= 1.0 + best_ratio(o, mx, my, c, s);
    if (product > 1e150) {  // fold into the log now and then instead of a log per observation
      log_sum += std::log(product);
      product = 1.0;
    }
  }
  return log_sum + std::log(product) + static_cast<double>(z.items.size()) * log_floor_;
}

void LandmarkLikelihood::log_likelihoods(const PreparedObservations& z, std::span<const double> x,
                                         std::span<const double> y, std::span<const double> theta,
                                         std::span<double> out) const {
  const std::size_t n = out.size();
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, n, kBlock),
      [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i < r.end(); ++i) out[i] = log_likelihood(z, x[i], y[i], theta[i]);
      },
      tbb::simple_partitioner());
}

std::optional<LandmarkLikelihood::Match> LandmarkLikelihood::best_match(const PreparedObservations::Item& o, double x,
                                                                       double y, double theta) const {
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  const double mx = x + c * o.x - s * o.y;
  const double my = y + s * o.x + c * o.y;
  std::uint32_t index = 0;
  const double ratio = best_ratio(o, mx, my, c, s, &index);
  if (!(ratio > 0.0)) return std::nullopt;
  return Match{index, ratio};
}

std::size_t LandmarkLikelihood::matched(const PreparedObservations& z, double x, double y, double theta) const {
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  std::size_t count = 0;
  for (const auto& o : z.items) {
    const double mx = x + c * o.x - s * o.y;
    const double my = y + s * o.x + c * o.y;
    if (best_ratio(o, mx, my, c, s) > 1.0) ++count;
  }
  return count;
}

}  // namespace vtb::localization
