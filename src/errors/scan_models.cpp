#include "vtb/errors/scan_models.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "vtb/core/error.hpp"

namespace vtb::errors {

namespace {

double effective_reflectivity(double reflectivity, double incidence_rad) {
  return std::max(0.0, reflectivity * std::cos(incidence_rad));
}

void check_window(std::int64_t window) {
  if (window % 2 == 0) {
    throw InputError(fmt::format("window = {} must be odd (the window is centred on the beam)", window), std::nullopt,
                     fmt::format("use {} or {}", window - 1, window + 1));
  }
}

}  // namespace

// ---- error.range_noise ----

RangeNoise::RangeNoise(const ComponentContext& ctx) : ErrorModel(ctx) {}

void RangeNoise::start(TimeNs) {
  model_ = NoiseModel(noise_.options());
  noise_rng_ = rng().fork("range_noise");
  model_.reset(noise_rng_);
}

std::optional<LaserScan> RangeNoise::process(const Sample<LaserScan>& in) {
  model_.advance(interval_s(in.stamp), noise_rng_);
  LaserScan out = *in.payload;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (!out.has_return(i)) continue;
    const double r = model_.corrupt(static_cast<double>(out.range_m[i]), 0.0, noise_rng_);
    out.range_m[i] = static_cast<float>(std::max(0.0, r));
  }
  return out;
}

// ---- error.range_limits ----

RangeLimits::RangeLimits(const ComponentContext& ctx) : ErrorModel(ctx) {}

void RangeLimits::configure() {
  if (min_range_.value() > max_range_.value()) {
    throw InputError(fmt::format("min_range_m = {} is larger than max_range_m = {}", min_range_.value(),
                                 max_range_.value()));
  }
}

std::optional<LaserScan> RangeLimits::process(const Sample<LaserScan>& in) {
  LaserScan out = *in.payload;
  const auto lo = static_cast<float>(min_range_.value());
  const auto hi = static_cast<float>(max_range_.value());
  const bool clamp = mode_.value() == "clamp";
  const double max_incidence = max_incidence_.value();
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (!out.has_return(i)) continue;
    if (static_cast<double>(std::abs(out.incidence_rad[i])) > max_incidence) {
      invalidate_beam(out, i);
      continue;
    }
    const float r = out.range_m[i];
    if (r < lo || r > hi) {
      if (clamp) {
        out.range_m[i] = std::clamp(r, lo, hi);
      } else {
        invalidate_beam(out, i);
      }
    }
  }
  out.range_min_m = std::max(out.range_min_m, lo);
  out.range_max_m = std::min(out.range_max_m, hi);
  return out;
}

// ---- error.beam_dropout ----

BeamDropout::BeamDropout(const ComponentContext& ctx) : ErrorModel(ctx) {}

void BeamDropout::configure() { bursts_ = EpisodeProcess(burst_rate_.value(), burst_duration_.value()); }

void BeamDropout::start(TimeNs) {
  bursts_ = EpisodeProcess(burst_rate_.value(), burst_duration_.value());
  beam_rng_ = rng().fork("beams");
  burst_rng_ = rng().fork("bursts");
  scans_ = scans_lost_ = beams_lost_ = 0;
}

std::optional<LaserScan> BeamDropout::process(const Sample<LaserScan>& in) {
  ++scans_;
  if (bursts_.active(in.stamp, burst_rng_)) {
    ++scans_lost_;
    if (burst_mode_.value() == "drop") return std::nullopt;
    LaserScan empty = *in.payload;
    for (std::size_t i = 0; i < empty.size(); ++i) invalidate_beam(empty, i);
    return empty;
  }
  LaserScan out = *in.payload;
  const double p = probability_.value();
  if (p > 0.0) {
    for (std::size_t i = 0; i < out.size(); ++i) {
      if (out.has_return(i) && beam_rng_.bernoulli(p)) {
        invalidate_beam(out, i);
        ++beams_lost_;
      }
    }
  }
  return out;
}

nlohmann::json BeamDropout::report() const {
  return {{"scans", scans_}, {"scans_lost", scans_lost_}, {"beams_lost", beams_lost_}};
}

// ---- error.window_dirt ----

WindowDirt::WindowDirt(const ComponentContext& ctx) : ErrorModel(ctx) {}

void WindowDirt::configure() {
  if (sectors_.value().size() % 2 != 0) {
    throw InputError(fmt::format("sectors_rad needs pairs of azimuths (from, to); it has {} values",
                                 sectors_.value().size()));
  }
}

WindowDirt::Blotch WindowDirt::draw_blotch(TimeNs born) {
  Blotch b;
  b.u = dirt_rng_.uniform();
  b.v = dirt_rng_.uniform();
  b.radius_rad = radius_.value() * dirt_rng_.uniform(0.5, 1.5);
  b.born = born;
  return b;
}

void WindowDirt::start(TimeNs now) {
  // The mask is drawn once, here; the scans only reveal it.
  dirt_rng_ = rng().fork("dirt");
  blotches_.clear();
  for (std::int64_t k = 0; k < count_.value(); ++k) blotches_.push_back(draw_blotch(now));
  born_set_ = false;
  next_new_ = kTimeMax;
  blocked_fraction_ = 0.0;
}

std::optional<LaserScan> WindowDirt::process(const Sample<LaserScan>& in) {
  const TimeNs t = in.stamp;
  if (!born_set_) {
    // Growth and new blotches count from the first scan (stamps may not be the run's clock).
    born_set_ = true;
    for (auto& b : blotches_) b.born = t;
    if (new_rate_.value() > 0.0) next_new_ = t + seconds_to_ns(dirt_rng_.exponential(new_rate_.value()));
  }
  while (next_new_ <= t) {
    blotches_.push_back(draw_blotch(next_new_));
    next_new_ += std::max<TimeNs>(1, seconds_to_ns(dirt_rng_.exponential(new_rate_.value())));
  }

  LaserScan out = *in.payload;
  const std::size_t n = out.size();
  if (n == 0) return out;
  const auto [az_lo_it, az_hi_it] = std::minmax_element(out.azimuth_rad.begin(), out.azimuth_rad.end());
  const auto [el_lo_it, el_hi_it] = std::minmax_element(out.elevation_rad.begin(), out.elevation_rad.end());
  const double az_lo = static_cast<double>(*az_lo_it);
  const double az_span = static_cast<double>(*az_hi_it) - az_lo;
  const double el_lo = static_cast<double>(*el_lo_it);
  const double el_span = static_cast<double>(*el_hi_it) - el_lo;

  struct Disc {
    double az, el, r2;
  };
  std::vector<Disc> discs;
  discs.reserve(blotches_.size());
  for (const auto& b : blotches_) {
    const double r = b.radius_rad + growth_.value() * std::max(0.0, ns_to_seconds(t - b.born));
    discs.push_back({az_lo + b.u * az_span, el_lo + b.v * el_span, r * r});
  }
  const auto& sectors = sectors_.value();
  const bool window_return = blocked_return_.value() == "window";
  std::size_t blocked = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double az = static_cast<double>(out.azimuth_rad[i]);
    const double el = static_cast<double>(out.elevation_rad[i]);
    bool is_blocked = false;
    for (std::size_t s = 0; s + 1 < sectors.size() && !is_blocked; s += 2) {
      // Counter-clockwise from sectors[s] to sectors[s+1], on the circle.
      const double width = std::fmod(sectors[s + 1] - sectors[s] + 4.0 * std::numbers::pi, 2.0 * std::numbers::pi);
      const double offset = std::fmod(az - sectors[s] + 4.0 * std::numbers::pi, 2.0 * std::numbers::pi);
      is_blocked = offset <= width;
    }
    for (std::size_t d = 0; d < discs.size() && !is_blocked; ++d) {
      const double daz = wrap_angle(az - discs[d].az);
      const double del = el - discs[d].el;
      is_blocked = daz * daz + del * del <= discs[d].r2;
    }
    if (!is_blocked) continue;
    ++blocked;
    if (window_return) {
      out.range_m[i] = static_cast<float>(window_range_.value());
      out.reflectivity[i] = 1.0F;
      out.incidence_rad[i] = 0.0F;
      out.object_id[i] = 0;
      out.hit_class[i] = HitClass::kOther;
    } else {
      invalidate_beam(out, i);
    }
  }
  blocked_fraction_ = static_cast<double>(blocked) / static_cast<double>(n);
  return out;
}

nlohmann::json WindowDirt::report() const {
  return {{"blotches", blotches_.size()}, {"blocked_fraction_last_scan", blocked_fraction_}};
}

// ---- error.reflectivity ----

ReflectivityErrors::ReflectivityErrors(const ComponentContext& ctx) : ErrorModel(ctx) { beam_rng_ = rng().fork("beams"); }

void ReflectivityErrors::configure() {
  if (!(rho_full_.value() > rho_min_.value())) {
    throw InputError(fmt::format("rho_full = {} must be larger than rho_min = {}", rho_full_.value(), rho_min_.value()));
  }
}

double ReflectivityErrors::return_probability(double reflectivity, double incidence_rad) const {
  const double s = effective_reflectivity(reflectivity, incidence_rad);
  return std::clamp((s - rho_min_.value()) / (rho_full_.value() - rho_min_.value()), 0.0, 1.0);
}

double ReflectivityErrors::sigma_m(double reflectivity, double incidence_rad) const {
  const double s = effective_reflectivity(reflectivity, incidence_rad);
  return sigma0_.value() / std::pow(std::max(s, epsilon_.value()), gamma_.value());
}

std::optional<LaserScan> ReflectivityErrors::process(const Sample<LaserScan>& in) {
  LaserScan out = *in.payload;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (!out.has_return(i)) continue;
    const double rho = static_cast<double>(out.reflectivity[i]);
    const double theta = static_cast<double>(out.incidence_rad[i]);
    // One uniform for the return decision and one normal for the noise per beam, always drawn,
    // so that changing a parameter does not shift the numbers of other beams.
    const bool returns = beam_rng_.uniform() < return_probability(rho, theta);
    const double w = beam_rng_.normal();
    if (!returns) {
      invalidate_beam(out, i);
      continue;
    }
    const double r = static_cast<double>(out.range_m[i]) + sigma_m(rho, theta) * w;
    out.range_m[i] = static_cast<float>(std::max(0.0, r));
  }
  return out;
}

// ---- error.class_noise ----

ClassNoise::ClassNoise(const ComponentContext& ctx) : ErrorModel(ctx) {
  per_class_[static_cast<std::size_t>(HitClass::kGround)] = declare_class("ground");
  per_class_[static_cast<std::size_t>(HitClass::kRock)] = declare_class("rock");
  per_class_[static_cast<std::size_t>(HitClass::kTree)] = declare_class("tree");
  per_class_[static_cast<std::size_t>(HitClass::kClutter)] = declare_class("clutter");
  per_class_[static_cast<std::size_t>(HitClass::kOther)] = declare_class("other");
  beam_rng_ = rng().fork("beams");
}

ClassNoise::ClassParams ClassNoise::declare_class(const char* cls) {
  ClassParams p;
  p.sigma = &param<double>(fmt::format("sigma_{}_m", cls), 0.0).unit("m").at_least(0.0)
                 .doc(fmt::format("range noise σ of returns from {}", cls));
  p.dropout = &param<double>(fmt::format("dropout_{}", cls), 0.0).range(0.0, 1.0)
                   .doc(fmt::format("probability that a return from {} is lost", cls));
  return p;
}

std::optional<LaserScan> ClassNoise::process(const Sample<LaserScan>& in) {
  LaserScan out = *in.payload;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (!out.has_return(i)) continue;
    const auto c = static_cast<std::size_t>(out.hit_class[i]);
    if (c >= per_class_.size() || per_class_[c].sigma == nullptr) continue;
    const bool lost = beam_rng_.uniform() < per_class_[c].dropout->value();
    const double w = beam_rng_.normal();
    if (lost) {
      invalidate_beam(out, i);
      continue;
    }
    const double r = static_cast<double>(out.range_m[i]) + per_class_[c].sigma->value() * w;
    out.range_m[i] = static_cast<float>(std::max(0.0, r));
  }
  return out;
}

// ---- error.median_filter / error.moving_average ----

MedianFilter::MedianFilter(const ComponentContext& ctx) : ErrorModel(ctx) {}
void MedianFilter::configure() { check_window(window_.value()); }
std::optional<LaserScan> MedianFilter::process(const Sample<LaserScan>& in) {
  return median_filter(*in.payload, static_cast<std::size_t>(window_.value()));
}

MovingAverage::MovingAverage(const ComponentContext& ctx) : ErrorModel(ctx) {}
void MovingAverage::configure() { check_window(window_.value()); }
std::optional<LaserScan> MovingAverage::process(const Sample<LaserScan>& in) {
  return moving_average(*in.payload, static_cast<std::size_t>(window_.value()));
}

// ---- error.mixed_pixels ----

MixedPixels::MixedPixels(const ComponentContext& ctx) : ErrorModel(ctx) { beam_rng_ = rng().fork("beams"); }

std::optional<LaserScan> MixedPixels::process(const Sample<LaserScan>& in) {
  const LaserScan& scan = *in.payload;
  LaserScan out = scan;
  std::vector<char> mixed(scan.size(), 0);
  const double threshold = threshold_.value();
  for (const auto& [begin, end] : scan_rows(scan)) {
    for (std::size_t i = begin; i + 1 < end; ++i) {
      if (!scan.has_return(i) || !scan.has_return(i + 1)) continue;
      const double a = static_cast<double>(scan.range_m[i]);
      const double b = static_cast<double>(scan.range_m[i + 1]);
      if (std::abs(a - b) <= threshold) continue;
      const bool happens = beam_rng_.bernoulli(probability_.value());
      const std::size_t which = beam_rng_.bernoulli(0.5) ? i : i + 1;
      const double u = beam_rng_.uniform();
      if (!happens || mixed[which] != 0) continue;
      mixed[which] = 1;
      const double near = std::min(a, b);
      const double far = std::max(a, b);
      out.range_m[which] = static_cast<float>(near + u * (far - near));
      out.hit_class[which] = HitClass::kOther;
      out.object_id[which] = 0;
    }
  }
  return out;
}

}  // namespace vtb::errors
