#include "vtb/sensors/landmarks.hpp"

#include <cmath>

#include "vtb/board/types.hpp"
#include "vtb/core/error.hpp"

namespace vtb {

using nlohmann::json;

json PayloadTraits<LandmarkObservations>::to_json(const LandmarkObservations& v) {
  json list = json::array();
  for (const auto& o : v.landmarks) {
    list.push_back({{"class", o.landmark_class},
                    {"x_m", o.x_m},
                    {"y_m", o.y_m},
                    {"range_m", o.range_m},
                    {"bearing_rad", o.bearing_rad},
                    {"diameter_m", o.diameter_m},
                    {"covariance", o.covariance},
                    {"identity", o.identity},
                    {"truth_id", o.truth_id}});
  }
  return json{{"landmarks", list}};
}

LandmarkObservations PayloadTraits<LandmarkObservations>::from_json(const json& j) {
  const json& list = json_member(j, "landmarks");
  if (!list.is_array()) throw InputError("LandmarkObservations 'landmarks' must be an array");
  LandmarkObservations v;
  v.landmarks.reserve(list.size());
  for (const auto& e : list) {
    LandmarkObservation o;
    const json& cls = json_member(e, "class");
    if (!cls.is_string()) throw InputError("a landmark observation's 'class' must be a string");
    o.landmark_class = cls.get<std::string>();
    o.x_m = json_number(e, "x_m");
    o.y_m = json_number(e, "y_m");
    o.range_m = json_number(e, "range_m");
    o.bearing_rad = json_number(e, "bearing_rad");
    o.diameter_m = json_number(e, "diameter_m");
    const json& cov = json_member(e, "covariance");
    if (!cov.is_array() || cov.size() != 4) throw InputError("a landmark observation's 'covariance' must have 4 numbers");
    for (std::size_t i = 0; i < 4; ++i) {
      if (!cov[i].is_number()) throw InputError("a landmark observation's 'covariance' must have 4 numbers");
      o.covariance[i] = cov[i].get<double>();
    }
    const json& identity = json_member(e, "identity");
    const json& truth = json_member(e, "truth_id");
    if (!identity.is_number_integer() || !truth.is_number_unsigned()) {
      throw InputError("a landmark observation's 'identity' and 'truth_id' must be integers");
    }
    o.identity = identity.get<std::int64_t>();
    o.truth_id = truth.get<std::uint32_t>();
    v.landmarks.push_back(std::move(o));
  }
  return v;
}

json PayloadTraits<LandmarkObservations>::schema() {
  const json item = json_schema::object({{"class", json_schema::string("landmark class")},
                                         {"x_m", json_schema::number("base_link, forward")},
                                         {"y_m", json_schema::number("base_link, left")},
                                         {"range_m", json_schema::number()},
                                         {"bearing_rad", json_schema::number()},
                                         {"diameter_m", json_schema::number("0 = unknown")},
                                         {"covariance", json_schema::number_array(4, "2x2 over x, y (m²)")},
                                         {"identity", json_schema::integer("-1 = anonymous")},
                                         {"truth_id", json_schema::integer("simulation truth id, 0 = unknown")}},
                                        {"class", "x_m", "y_m", "range_m", "bearing_rad", "diameter_m", "covariance",
                                         "identity", "truth_id"},
                                        "vtb.LandmarkObservation");
  return json_schema::object({{"landmarks", json{{"type", "array"}, {"items", item}}}}, {"landmarks"},
                             "vtb.LandmarkObservations");
}

LandmarkObservation LandmarkObservation::from_range_bearing(std::string landmark_class, double range_m,
                                                           double bearing_rad, double sigma_range_m,
                                                           double sigma_bearing_rad) {
  LandmarkObservation o;
  o.landmark_class = std::move(landmark_class);
  o.range_m = range_m;
  o.bearing_rad = bearing_rad;
  const double c = std::cos(bearing_rad);
  const double s = std::sin(bearing_rad);
  o.x_m = range_m * c;
  o.y_m = range_m * s;
  const double vr = sigma_range_m * sigma_range_m;
  const double vt = range_m * range_m * sigma_bearing_rad * sigma_bearing_rad;  // tangential
  const double cxy = c * s * (vr - vt);
  o.covariance = {c * c * vr + s * s * vt, cxy, cxy, s * s * vr + c * c * vt};
  return o;
}

}  // namespace vtb
