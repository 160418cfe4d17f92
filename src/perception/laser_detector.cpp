#include "vtb/perception/laser_detector.hpp"

#include "vtb/sensors/sim/mounted.hpp"

namespace vtb::perception {

LaserLandmarkDetector::LaserLandmarkDetector(const ComponentContext& ctx, const std::string& scan_doc,
                                             const std::string& landmarks_doc)
    : Component(ctx),
      scan_(input<LaserScan>("scan", InputKind::kTrigger, scan_doc)),
      landmarks_(output<LandmarkObservations>("landmarks", landmarks_doc, "base")),
      x_(param<double>("x_m", 0.0).unit("m").range(-100.0, 100.0).doc("laser mount, forward (set to the laser's mounting)")),
      y_(param<double>("y_m", 0.0).unit("m").range(-100.0, 100.0).doc("laser mount, left (set to the laser's mounting)")),
      z_(param<double>("z_m", 0.0).unit("m").range(-100.0, 100.0).doc("laser mount, up (set to the laser's mounting)")),
      roll_(param<double>("roll_rad", 0.0).unit("rad").range(-6.3, 6.3).doc("laser mount roll (set to the laser's mounting)")),
      pitch_(param<double>("pitch_rad", 0.0).unit("rad").range(-6.3, 6.3)
                 .doc("laser mount pitch, positive looks down (set to the laser's mounting)")),
      yaw_(param<double>("yaw_rad", 0.0).unit("rad").range(-6.3, 6.3).doc("laser mount yaw (set to the laser's mounting)")) {}

void LaserLandmarkDetector::update_mount() {
  T_robot_sensor_ = sim::mount_transform(x_.value(), y_.value(), z_.value(), roll_.value(), pitch_.value(), yaw_.value());
}

void LaserLandmarkDetector::react(TimeNs) {
  scan_.consume([&](const Sample<LaserScan>& s) { landmarks_.publish(s.stamp, detect(s.value())); });
}

}  // namespace vtb::perception
