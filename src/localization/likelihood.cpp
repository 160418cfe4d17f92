#include "vtb/localization/likelihood.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include "vtb/core/error.hpp"
#include "vtb/core/fast_exp.hpp"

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

PreparedObservations LandmarkLikelihood::prepare(std::span<const LocalLandmark> local_map) const {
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

// Scores the candidates of one observation at one map point: keeps the best
// (1 - clutter) * density / floor over the landmarks it is shown. The same code serves the
// per-point grid query and the per-block candidate lists, so both give bit-identical values.
struct LandmarkLikelihood::Scorer {
  const LandmarkLikelihood& model;
  const PreparedObservations::Item& o;
  double mx, my, c, s;
  double r2 = o.gate_radius_m * o.gate_radius_m;
  double best = 0.0;
  double best_m2 = 0.0;
  double best_sigma_xy = 0.0;
  std::uint32_t best_index = 0;

  [[gnu::always_inline]] void operator()(const LandmarkIndex::Entry& e) {
    const double dx = e.x - mx;
    const double dy = e.y - my;
    if (dx * dx + dy * dy > r2) return;
    // Residual in the robot frame, where the observation covariance lives (the map sigma is
    // isotropic, so it is the same in either frame).
    double rx = c * dx + s * dy;
    double ry = -s * dx + c * dy;
    if (!model.range_bias_.empty()) {  // the observation corrected to range - bias along its line of sight
      const double b = model.range_bias_[e.index];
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
    if (m2 > model.m2_cutoff_) return;  // outside the gate in Mahalanobis terms: contributes ~0
    double size2 = 0.0;
    if (o.diameter > 0.0 && e.diameter > 0.0) {
      const double d = o.diameter - e.diameter;
      size2 += d * d / (o.sigma_diameter2 + model.size_frac2_ * e.diameter * e.diameter + model.size_min2_);
    }
    if (o.height > 0.0 && e.height > 0.0) {
      const double d = o.height - e.height;
      size2 += d * d / (o.sigma_height2 + model.size_frac2_ * e.height * e.height + model.size_min2_);
    }
    const double wide_w = model.options_.wide_weight;
    double density = exp_nonpositive(-0.5 * (m2 + size2));
    if (wide_w > 0.0)
      density = (1.0 - wide_w) * density + wide_w * model.inv_k2_ * exp_nonpositive(-0.5 * (m2 * model.inv_k2_ + size2));
    const double value = density * norm;
    if (value > best) {
      best = value;
      best_m2 = m2;
      best_sigma_xy = e.sigma_xy;
      best_index = e.index;
    }
  }
};

double LandmarkLikelihood::best_ratio(const PreparedObservations::Item& o, double mx, double my, double c,
                                      double s, std::uint32_t* best_index) const {
  Scorer scorer{*this, o, mx, my, c, s};
  index_.for_each_near(o.class_id, mx, my, o.gate_radius_m, scorer);
  if (best_index && scorer.best > 0.0) *best_index = scorer.best_index;
  return scorer.best * match_scale_;
}

namespace {
// log of prod_j (floor + ratio_j floor) for one pose: the product of (1 + ratio_j), folded into the
// log now and then instead of a log per observation, plus m log(floor). `ratio(j)` gives
// observation j's best ratio from the pose; the one place that sums them, so the batch and the
// single-pose evaluation agree bit for bit.
template <class Ratio>
double fold_log_likelihood(std::size_t m, double log_floor, Ratio&& ratio) {
  double log_sum = 0.0;
  double product = 1.0;
  for (std::size_t j = 0; j < m; ++j) {
    product *= 1.0 + ratio(j);
    if (product > 1e150) {
      log_sum += std::log(product);
      product = 1.0;
    }
  }
  return log_sum + std::log(product) + static_cast<double>(m) * log_floor;
}
}  // namespace

double LandmarkLikelihood::log_likelihood(const PreparedObservations& z, double x, double y, double theta) const {
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  return fold_log_likelihood(z.items.size(), log_floor_, [&](std::size_t j) {
    const auto& o = z.items[j];
    return best_ratio(o, x + c * o.x - s * o.y, y + s * o.x + c * o.y, c, s);
  });
}

void LandmarkLikelihood::log_likelihoods(const PreparedObservations& z, std::span<const double> x,
                                         std::span<const double> y, std::span<const double> theta,
                                         std::span<double> out) const {
  const std::size_t n = out.size();
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, n, kBlock),
      [&](const tbb::blocked_range<std::size_t>& r) { log_likelihoods_block(z, x, y, theta, out, r.begin(), r.end()); },
      tbb::simple_partitioner());
}

// One block of particles. A tracking cloud is compact, so for each observation the block's
// particles all look into the same small part of the map: collect those candidates once (the
// landmarks within the gate of the rectangle that holds the observation as every particle of the
// block sees it) and score each particle against that short list instead of one grid query per
// particle. Where the rectangle is large (global search), each particle queries the grid. Both
// paths visit a particle's candidates in the same order (grid rows, then cells, then entries)
// and score them with the same code, so the values equal log_likelihood()'s bit for bit.
void LandmarkLikelihood::log_likelihoods_block(const PreparedObservations& z, std::span<const double> x,
                                               std::span<const double> y, std::span<const double> theta,
                                               std::span<double> out, std::size_t begin, std::size_t end) const {
  constexpr std::size_t kMaxListCells = 16;  // beyond this many grid cells, query per particle
  const std::size_t count = end - begin;
  std::vector<double> cos_theta(count), sin_theta(count);
  for (std::size_t i = 0; i < count; ++i) {
    cos_theta[i] = std::cos(theta[begin + i]);
    sin_theta[i] = std::sin(theta[begin + i]);
  }
  const std::size_t m = z.items.size();
  std::vector<LandmarkIndex::Entry> candidates;
  std::vector<std::size_t> list_start(m + 1, 0);
  std::vector<char> use_list(m, 0);
  for (std::size_t j = 0; j < m; ++j) {
    const auto& o = z.items[j];
    double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
    for (std::size_t i = 0; i < count; ++i) {
      const double c = cos_theta[i];
      const double s = sin_theta[i];
      const double mx = x[begin + i] + c * o.x - s * o.y;
      const double my = y[begin + i] + s * o.x + c * o.y;
      x0 = std::min(x0, mx);
      x1 = std::max(x1, mx);
      y0 = std::min(y0, my);
      y1 = std::max(y1, my);
    }
    const double g = o.gate_radius_m;
    list_start[j] = candidates.size();
    // Non-finite poses make the rectangle NaN: those blocks take the per-particle path.
    if (std::isfinite(x0 + x1 + y0 + y1) &&
        index_.cells_overlapping(o.class_id, x0 - g, y0 - g, x1 + g, y1 + g) <= kMaxListCells) {
      use_list[j] = 1;
      const double cx = 0.5 * (x0 + x1);
      const double cy = 0.5 * (y0 + y1);
      const double half = 0.5 * std::max(x1 - x0, y1 - y0) + g;
      index_.for_each_near(o.class_id, cx, cy, half, [&](const LandmarkIndex::Entry& e) {
        if (e.x >= x0 - g && e.x <= x1 + g && e.y >= y0 - g && e.y <= y1 + g) candidates.push_back(e);
      });
    }
  }
  list_start[m] = candidates.size();

  for (std::size_t i = 0; i < count; ++i) {
    const double px = x[begin + i];
    const double py = y[begin + i];
    const double c = cos_theta[i];
    const double s = sin_theta[i];
    out[begin + i] = fold_log_likelihood(m, log_floor_, [&](std::size_t j) {
      const auto& o = z.items[j];
      const double mx = px + c * o.x - s * o.y;
      const double my = py + s * o.x + c * o.y;
      if (!use_list[j]) return best_ratio(o, mx, my, c, s);
      Scorer scorer{*this, o, mx, my, c, s};
      for (std::size_t k = list_start[j]; k < list_start[j + 1]; ++k) scorer(candidates[k]);
      return scorer.best * match_scale_;
    });
  }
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

PoseInformation& PoseInformation::operator+=(const PoseInformation& o) {
  xx += o.xx, xy += o.xy, xt += o.xt, yy += o.yy, yt += o.yt, tt += o.tt;
  return *this;
}

// J^T I J with J = d(from) / d(to) = [[1 0 a] [0 1 b] [0 0 1]]: a turn of `to` by d theta moves
// `from` by d theta * perp(from - to).
PoseInformation PoseInformation::moved(const Pose2& from, const Pose2& to) const {
  const double a = -(from.y - to.y), b = from.x - to.x;
  PoseInformation r = *this;
  r.xt = a * xx + b * xy + xt;
  r.yt = a * xy + b * yy + yt;
  r.tt = a * r.xt + b * r.yt + (a * xt + b * yt + tt);
  return r;
}

PoseInformation::Sigmas PoseInformation::sigmas() const {
  // The inverse by cofactors; a (near-)singular information leaves the sigmas infinite.
  const double c00 = yy * tt - yt * yt, c01 = xt * yt - xy * tt, c02 = xy * yt - xt * yy;
  const double det = xx * c00 + xy * c01 + xt * c02;
  Sigmas r;
  if (!(det > 1e-9 * std::max(xx * yy * tt, 1e-300))) return r;
  const double var_x = c00 / det, var_y = (xx * tt - xt * xt) / det, var_t = (xx * yy - xy * xy) / det;
  if (var_x >= 0.0 && var_y >= 0.0 && var_t >= 0.0) {
    r.xy_m = std::sqrt(var_x + var_y);
    r.heading_rad = std::sqrt(var_t);
  }
  return r;
}

LandmarkLikelihood::Consistency LandmarkLikelihood::consistency(const PreparedObservations& z, double x, double y,
                                                                double theta) const {
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  Consistency r;
  double nis = 0.0;
  // Fisher information of (x, y, theta) from the matched positions: each match's residual in the
  // robot frame changes by R^T per unit of (x, y) and by (-o.y, o.x) per radian, against its
  // S = observation covariance + map sigma^2 I.
  PoseInformation& info = r.information;
  for (const auto& o : z.items) {
    const double mx = x + c * o.x - s * o.y;
    const double my = y + s * o.x + c * o.y;
    Scorer scorer{*this, o, mx, my, c, s};
    index_.for_each_near(o.class_id, mx, my, o.gate_radius_m, scorer);
    if (scorer.best * match_scale_ > 1.0) {
      ++r.matched;
      nis += scorer.best_m2;
      const double v = scorer.best_sigma_xy * scorer.best_sigma_xy;
      const double sa = o.a + v, sb = o.b, sc = o.c + v;
      const double det = sa * sc - sb * sb;
      if (!(det > 0.0)) continue;
      const double ia = sc / det, ib = -sb / det, ic = sa / det;  // S^-1
      const std::array<std::array<double, 2>, 3> col{{{c, -s}, {s, c}, {-o.y, o.x}}};  // d residual / d (x, y, theta)
      const auto product = [&](int i, int j) {
        const auto& u = col[i];
        const auto& w = col[j];
        return u[0] * (ia * w[0] + ib * w[1]) + u[1] * (ib * w[0] + ic * w[1]);
      };
      info += PoseInformation{product(0, 0), product(0, 1), product(0, 2), product(1, 1), product(1, 2), product(2, 2)};
    }
  }
  r.mean_nis = r.matched ? nis / static_cast<double>(r.matched) : 0.0;
  return r;
}

std::size_t LandmarkLikelihood::matched(const PreparedObservations& z, double x, double y, double theta) const {
  return consistency(z, x, y, theta).matched;
}

}  // namespace vtb::localization
