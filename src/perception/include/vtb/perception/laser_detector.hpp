#pragma once
// The component frame shared by the laser landmark detectors (perception.laser_tree_detector,
// perception.laser_rock_detector): the laser's mount pose on the base as the six mount parameters
// of the simulated sensors (x_m, y_m, z_m, roll_rad, pitch_rad, yaw_rad), one input `scan`, one
// output `landmarks` (robot frame "base") with one local landmark map per scan. A derived
// detector declares its own parameters, fills and validates its configuration in configure()
// through configure_detector(), and detects in detect().

#include <string>
#include <utility>

#include <fmt/format.h>

#include "vtb/board/component.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/geometry.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::perception {

class LaserLandmarkDetector : public Component {
 public:
  /// Runs detect() on every new scan and publishes its landmarks with the scan's stamp.
  void react(TimeNs now) final;

 protected:
  LaserLandmarkDetector(const ComponentContext& ctx, const std::string& scan_doc, const std::string& landmarks_doc);

  /// Checks `config` (its validate() throws InputError naming the field), with this component's
  /// name and type in the message, and builds T_robot_sensor from the mount parameters.
  template <class Options>
  void configure_detector(const Options& options) {
    try {
      options.validate();
    } catch (const InputError& e) {
      throw InputError(fmt::format("{} ({}): {}", name(), type(), e.message()), std::nullopt, "fix the parameter");
    }
    update_mount();
  }

  /// The laser's mount pose on the base (valid after configure_detector()).
  [[nodiscard]] const Isometry3& T_robot_sensor() const { return T_robot_sensor_; }

  /// The local landmark map of one scan, in the robot frame.
  [[nodiscard]] virtual LandmarkObservations detect(const LaserScan& scan) = 0;

 private:
  void update_mount();

  Input<LaserScan>& scan_;
  Output<LandmarkObservations>& landmarks_;
  Param<double>& x_;
  Param<double>& y_;
  Param<double>& z_;
  Param<double>& roll_;
  Param<double>& pitch_;
  Param<double>& yaw_;
  Isometry3 T_robot_sensor_ = Isometry3::Identity();
};

}  // namespace vtb::perception
