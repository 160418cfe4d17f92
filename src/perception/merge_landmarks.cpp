#include "vtb/perception/merge_landmarks.hpp"

namespace vtb::perception {

void MergeLandmarks::react(TimeNs now) {
  LandmarkObservations merged;
  std::size_t samples = 0;
  for (auto* in : inputs_) {
    in->consume([&](const Sample<LandmarkObservations>& s) {
      ++samples;
      const auto& l = s.value().landmarks;
      merged.landmarks.insert(merged.landmarks.end(), l.begin(), l.end());
    });
  }
  if (samples == 0) return;
  merged_samples_ += samples;
  landmarks_ += merged.landmarks.size();
  out_.publish(now, std::move(merged));
}

nlohmann::json MergeLandmarks::report() const {
  return {{"input_samples", merged_samples_}, {"landmarks", landmarks_}};
}

}  // namespace vtb::perception
