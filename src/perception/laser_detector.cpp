#include "vtb/perception/laser_detector.hpp"

namespace vtb::perception {

LaserLandmarkDetector::LaserLandmarkDetector(const ComponentContext& ctx, const std::string& scan_doc,
                                             const std::string& landmarks_doc)
    : Component(ctx),
      scan_(input<LaserScan>("scan", InputKind::kTrigger, scan_doc)),
      landmarks_(output<LandmarkObservations>("landmarks", landmarks_doc, std::string(kBaseLinkFrame))) {}

void LaserLandmarkDetector::react(TimeNs) {
  scan_.consume([&](const Sample<LaserScan>& s) {
    landmarks_.publish(s.stamp, detect(s.value(), mounts_.T_target(frames(), s.frame)));
  });
}

}  // namespace vtb::perception
