#include "vtb/robot/types.hpp"

#include "vtb/board/types.hpp"

namespace vtb {

using nlohmann::json;

json PayloadTraits<WheelEncoders>::to_json(const WheelEncoders& v) {
  return json{{"left_m", v.left_m}, {"right_m", v.right_m}, {"track_width_m", v.track_width_m}};
}
WheelEncoders PayloadTraits<WheelEncoders>::from_json(const json& j) {
  return WheelEncoders{json_number(j, "left_m"), json_number(j, "right_m"), json_number(j, "track_width_m")};
}
json PayloadTraits<WheelEncoders>::schema() {
  return json_schema::object({{"left_m", json_schema::number("cumulative left wheel travel (m)")},
                              {"right_m", json_schema::number("cumulative right wheel travel (m)")},
                              {"track_width_m", json_schema::number("nominal track width (m)")}},
                             {"left_m", "right_m", "track_width_m"}, "vtb.WheelEncoders");
}

}  // namespace vtb
