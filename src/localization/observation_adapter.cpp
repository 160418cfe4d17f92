#include "vtb/localization/observation_adapter.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "vtb/core/error.hpp"
#include "vtb/core/suggest.hpp"

namespace vtb::localization {

namespace {

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t end = std::min(text.find(sep, begin), text.size());
    std::string part = text.substr(begin, end - begin);
    const auto a = part.find_first_not_of(" \t");
    const auto b = part.find_last_not_of(" \t");
    part = a == std::string::npos ? std::string() : part.substr(a, b - a + 1);
    if (!part.empty()) parts.push_back(part);
    begin = end + 1;
  }
  return parts;
}

// 1 + c0 + c2 b^2 + c4 b^4.
double correction_scale(const std::vector<double>& c, double b) {
  const double b2 = b * b;
  return 1.0 + c[0] + (c.size() > 1 ? c[1] * b2 : 0.0) + (c.size() > 2 ? c[2] * b2 * b2 : 0.0);
}

// "from=to" entries of the class map; throws InputError for a malformed entry.
std::unordered_map<std::string, std::string> parse_class_map(const std::string& text) {
  std::unordered_map<std::string, std::string> table;
  for (const auto& entry : split(text, ',')) {
    const auto eq = entry.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == entry.size()) {
      throw InputError(fmt::format("class_map entry '{}' is not observation_class=map_class", entry), std::nullopt,
                       "e.g. class_map: \"landmark=tube,boulder=rock\"");
    }
    std::string from = entry.substr(0, eq), to = entry.substr(eq + 1);
    from.erase(from.find_last_not_of(" \t") + 1);
    to.erase(0, to.find_first_not_of(" \t"));
    table[from] = to;
  }
  return table;
}

bool usable(const LocalLandmark& z) {
  const double det = z.cov_xx * z.cov_yy - z.cov_xy * z.cov_xy;
  return std::isfinite(z.x) && std::isfinite(z.y) && std::isfinite(det) && z.cov_xx > 0.0 && det > 0.0 &&
         std::isfinite(z.diameter) && z.diameter >= 0.0;
}

}  // namespace

void ObservationAdapterOptions::validate() const {
  if (!(sigma_range_m >= 0.0) || !std::isfinite(sigma_range_m))
    throw InputError(fmt::format("sigma_range_m = {} (must be >= 0 and finite)", sigma_range_m));
  if (!(sigma_range_per_m >= 0.0) || !std::isfinite(sigma_range_per_m))
    throw InputError(fmt::format("sigma_range_per_m = {} (must be >= 0 and finite)", sigma_range_per_m));
  if (!(sigma_bearing_rad > 0.0) || !std::isfinite(sigma_bearing_rad))
    throw InputError(fmt::format("sigma_bearing_rad = {} (must be > 0 and finite)", sigma_bearing_rad));
  if (!(map_sigma_min_m >= 0.0) || !std::isfinite(map_sigma_min_m))
    throw InputError(fmt::format("map_sigma_min_m = {} (must be >= 0 and finite)", map_sigma_min_m));
  (void)parse_class_map(class_map);
  const auto& c = range_correction_bearing;
  bool ok = c.size() <= 3;
  for (double v : c) ok = ok && std::isfinite(v);
  // The factor must stay positive over the bearings it is applied to (|bearing| clamped to 1 rad).
  for (double b = 0.0; ok && !c.empty() && b <= 1.0; b += 0.01) ok = correction_scale(c, b) > 0.05;
  if (!ok) {
    throw InputError(
        "range_correction_bearing must be up to 3 finite numbers [c0, c2, c4] with 1 + c0 + c2 b^2 + c4 b^4 > 0.05 "
        "for |b| <= 1 rad");
  }
}

ObservationAdapter::ObservationAdapter(const ObservationAdapterOptions& options, const LandmarkMap& global)
    : options_(options) {
  options_.validate();
  class_map_ = parse_class_map(options_.class_map);
  if (!options_.use_identity && !global.empty()) {  // an empty map knows no classes: nothing matches anyway
    for (const auto& [from, to] : class_map_) {
      if (global.find_class(to)) continue;
      std::vector<std::string> names(global.class_names().begin(), global.class_names().end());
      throw InputError(fmt::format("class_map maps '{}' to '{}', which the map does not have", from, to),
                       std::nullopt, suggestion_for(to, names));
    }
  }
  ignored_ = split(options_.ignore_classes, ',');
  for (const Landmark& l : global.landmarks()) {
    const std::string cls = options_.use_identity ? fmt::format("id:{}", l.id) : global.class_name(l.class_id);
    map_.add(l.id, cls, l.x, l.y, l.z, l.diameter, l.height, std::max(l.sigma_xy, options_.map_sigma_min_m));
  }
  for (const Landmark& l : map_.landmarks()) map_variance_m2_ += l.sigma_xy * l.sigma_xy;
  if (!map_.empty()) map_variance_m2_ /= static_cast<double>(map_.size());
}

double ObservationAdapter::range_factor(double bearing_rad) const {
  const auto& c = options_.range_correction_bearing;
  if (c.empty()) return 1.0;
  const double b = std::min(std::abs(bearing_rad), 1.0);  // the fit's domain: a forward camera's field of view
  const double scale = correction_scale(c, b);
  return scale > 0.0 ? 1.0 / scale : 1.0;  // validated: > 0 over the field of view
}

ClassId ObservationAdapter::class_of(const LandmarkObservation& o) const {
  if (options_.use_identity) {
    if (o.identity >= 0 && o.identity <= std::numeric_limits<std::uint32_t>::max()) {
      if (const auto i = map_.find(static_cast<std::uint32_t>(o.identity))) return map_[*i].class_id;
    }
    return kUnknownClass;
  }
  const auto it = class_map_.find(o.landmark_class);
  const auto c = map_.find_class(it == class_map_.end() ? o.landmark_class : it->second);
  return c ? *c : kUnknownClass;
}

ObservationAdapter::Result ObservationAdapter::convert(const LandmarkObservations& observations) const {
  Result r;
  for (const LandmarkObservation& o : observations.landmarks) {
    if (std::find(ignored_.begin(), ignored_.end(), o.landmark_class) != ignored_.end()) {
      ++r.ignored;
      continue;
    }
    const ClassId cls = class_of(o);
    const double f = range_factor(o.bearing_rad);
    LocalLandmark z;
    if (options_.sigma_range_m > 0.0) {
      const double range_m = o.range_m * f;
      z = LocalLandmark::from_range_bearing(cls, range_m, o.bearing_rad,
                                            options_.sigma_range_m + options_.sigma_range_per_m * range_m,
                                            options_.sigma_bearing_rad);
      z.diameter = o.diameter_m;
    } else {
      z = to_local_landmark(o, cls, f);
    }
    if (!usable(z)) {
      ++r.nonfinite;
      continue;
    }
    if (cls == kUnknownClass) {
      ++r.unknown;
      continue;
    }
    r.local.push_back(z);
  }
  return r;
}

}  // namespace vtb::localization
