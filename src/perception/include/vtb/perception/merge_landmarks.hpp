#pragma once
// perception.merge_landmarks: one local landmark map from several detectors (e.g. the tree
// detectors of a front and a rear laser). Every detection published on any input in one instant
// goes into one output sample stamped with that instant, in input order (a, b, c, d), so the
// Visual GPS weighs all of them jointly, once. All inputs are detections in base_link.

#include <array>
#include <cstdint>

#include "vtb/board/component.hpp"
#include "vtb/sensors/landmarks.hpp"

namespace vtb::perception {

class MergeLandmarks final : public Component {
 public:
  explicit MergeLandmarks(const ComponentContext& ctx) : Component(ctx) {}
  void react(TimeNs now) override;
  [[nodiscard]] nlohmann::json report() const override;

 private:
  std::array<Input<LandmarkObservations>*, 4> inputs_{
      &input<LandmarkObservations>("a", InputKind::kTrigger, "local landmarks (base_link)"),
      &input<LandmarkObservations>("b", InputKind::kTrigger, "local landmarks (base_link), optional"),
      &input<LandmarkObservations>("c", InputKind::kTrigger, "local landmarks (base_link), optional"),
      &input<LandmarkObservations>("d", InputKind::kTrigger, "local landmarks (base_link), optional")};
  Output<LandmarkObservations>& out_ =
      output<LandmarkObservations>("landmarks", "all detections of this instant, one local map",
                                   std::string(kBaseLinkFrame));
  std::uint64_t merged_samples_ = 0;
  std::uint64_t landmarks_ = 0;
};

}  // namespace vtb::perception
