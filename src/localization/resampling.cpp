#include "vtb/localization/resampling.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "vtb/core/error.hpp"

namespace vtb::localization {
namespace {

// Normalized cumulative weights; the last entry is exactly 1.
std::vector<double> cumulative(std::span<const double> weights) {
  double total = 0.0;
  for (std::size_t i = 0; i < weights.size(); ++i) {
    const double w = weights[i];
    if (!std::isfinite(w) || w < 0.0)
      throw InputError(fmt::format("resampling: weight {} is {} (weights must be finite and >= 0)", i, w));
    total += w;
  }
  if (!(total > 0.0) || !std::isfinite(total)) throw InputError("resampling: the weights sum to zero (or overflow)");
  std::vector<double> cdf(weights.size());
  double running = 0.0;
  for (std::size_t i = 0; i < weights.size(); ++i) {
    running += weights[i];
    cdf[i] = running / total;
  }
  cdf.back() = 1.0;
  return cdf;
}

// Walks ascending pointers u (in [0, 1)) through the cdf.
template <class PointerAt>
void walk(const std::vector<double>& cdf, std::size_t count, PointerAt pointer_at, std::vector<std::size_t>& out) {
  std::size_t j = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const double u = pointer_at(i);
    while (j + 1 < cdf.size() && cdf[j] <= u) ++j;
    out.push_back(j);
  }
}

// `count` sorted uniforms in [0, 1) in O(count): normalized partial sums of exponentials.
std::vector<double> sorted_uniforms(std::size_t count, RandomStream& rng) {
  std::vector<double> u(count);
  double sum = 0.0;
  for (std::size_t i = 0; i < count; ++i) {
    sum += rng.exponential(1.0);
    u[i] = sum;
  }
  sum += rng.exponential(1.0);
  for (auto& v : u) v /= sum;
  return u;
}

}  // namespace

ResamplingScheme parse_resampling_scheme(std::string_view name) {
  if (name == "systematic") return ResamplingScheme::systematic;
  if (name == "stratified") return ResamplingScheme::stratified;
  if (name == "residual") return ResamplingScheme::residual;
  if (name == "multinomial") return ResamplingScheme::multinomial;
  throw InputError(fmt::format("unknown resampling scheme '{}'", name), std::nullopt,
                   "valid schemes: systematic, stratified, residual, multinomial");
}

std::string_view to_string(ResamplingScheme scheme) {
  switch (scheme) {
    case ResamplingScheme::systematic: return "systematic";
    case ResamplingScheme::stratified: return "stratified";
    case ResamplingScheme::residual: return "residual";
    case ResamplingScheme::multinomial: return "multinomial";
  }
  return "?";
}

std::vector<std::size_t> resample(std::span<const double> weights, std::size_t count, ResamplingScheme scheme,
                                  RandomStream& rng) {
  std::vector<std::size_t> out;
  if (count == 0) return out;
  if (weights.empty()) throw InputError("resampling: no weights");
  const std::vector<double> cdf = cumulative(weights);
  out.reserve(count);
  const double n = static_cast<double>(count);
  switch (scheme) {
    case ResamplingScheme::systematic: {
      const double u0 = rng.uniform();
      walk(cdf, count, [&](std::size_t i) { return (static_cast<double>(i) + u0) / n; }, out);
      break;
    }
    case ResamplingScheme::stratified:
      walk(cdf, count, [&](std::size_t i) { return (static_cast<double>(i) + rng.uniform()) / n; }, out);
      break;
    case ResamplingScheme::multinomial: {
      const auto u = sorted_uniforms(count, rng);
      walk(cdf, count, [&](std::size_t i) { return u[i]; }, out);
      break;
    }
    case ResamplingScheme::residual: {
      std::vector<double> residual(weights.size());
      std::size_t copied = 0;
      double previous = 0.0;
      for (std::size_t i = 0; i < weights.size(); ++i) {
        const double expected = (cdf[i] - previous) * n;
        previous = cdf[i];
        const double copies = std::floor(expected);
        const auto k = static_cast<std::size_t>(copies);
        for (std::size_t c = 0; c < k && copied < count; ++c, ++copied) out.push_back(i);
        residual[i] = expected - copies;
      }
      if (copied < count) {
        double total = 0.0;
        for (double r : residual) total += r;
        if (!(total > 0.0)) {  // rounding left no residual mass: fall back to the weights
          residual.assign(weights.begin(), weights.end());
        }
        const std::vector<double> rcdf = cumulative(residual);
        const auto u = sorted_uniforms(count - copied, rng);
        std::vector<std::size_t> extra;
        walk(rcdf, count - copied, [&](std::size_t i) { return u[i]; }, extra);
        out.insert(out.end(), extra.begin(), extra.end());
        std::sort(out.begin(), out.end());
      }
      break;
    }
  }
  return out;
}

std::vector<std::size_t> resample(std::span<const double> weights, ResamplingScheme scheme, RandomStream& rng) {
  return resample(weights, weights.size(), scheme, rng);
}

double effective_sample_size(std::span<const double> weights) {
  double sum = 0.0;
  double sum2 = 0.0;
  for (double w : weights) {
    sum += w;
    sum2 += w * w;
  }
  if (!(sum > 0.0) || !(sum2 > 0.0)) return 0.0;
  return sum * sum / sum2;
}

double log_sum_exp(std::span<const double> values) {
  double m = -std::numeric_limits<double>::infinity();
  for (double v : values) m = std::max(m, v);
  if (!std::isfinite(m)) return m;  // all -inf (or empty) -> -inf; +inf -> +inf
  double s = 0.0;
  for (double v : values) s += std::exp(v - m);
  return m + std::log(s);
}

double effective_sample_size_from_log(std::span<const double> log_weights) {
  double m = -std::numeric_limits<double>::infinity();
  for (double v : log_weights) {
    if (std::isnan(v)) throw InputError("effective sample size: a log-weight is NaN");
    m = std::max(m, v);
  }
  if (!std::isfinite(m)) return 0.0;
  double sum = 0.0;
  double sum2 = 0.0;
  for (double v : log_weights) {
    const double w = std::exp(v - m);
    sum += w;
    sum2 += w * w;
  }
  return sum * sum / sum2;
}

}  // namespace vtb::localization
