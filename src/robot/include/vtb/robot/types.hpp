#pragma once
// Payloads published by the rover: wheel encoder readings (the commanded wheel motion, blind to
// slip; what wheel odometry integrates).

#include <nlohmann/json.hpp>

#include "vtb/board/payload.hpp"

namespace vtb {

/// Cumulative rolled distance of the left and right wheels (wheel angle x wheel radius, metres,
/// signed) since the start, as wheel encoders report it. The ground moves by less when the wheels
/// slip; these numbers do not know that.
struct WheelEncoders {
  double left_m = 0.0;          ///< left side (mean of its wheels)
  double right_m = 0.0;         ///< right side
  double track_width_m = 0.0;   ///< nominal distance between the left and right wheel contacts
  friend bool operator==(const WheelEncoders&, const WheelEncoders&) = default;
};

template <>
struct PayloadTraits<WheelEncoders> {
  static constexpr std::string_view name = "vtb.WheelEncoders";
  static nlohmann::json to_json(const WheelEncoders& v);
  static WheelEncoders from_json(const nlohmann::json& j);
  static nlohmann::json schema();
};

}  // namespace vtb
