#include "vtb/record/recording_frames.hpp"

#include <algorithm>
#include <map>

namespace vtb::record {

std::vector<MovingLink> RecordingFrames::moving_of(const OutputBase& output) const {
  std::vector<MovingLink> links;
  for (const auto& [source, link] : moving) {
    if (source == &output) links.push_back(link);
  }
  return links;
}

RecordingFrames plan_recording_frames(const Board& board, const std::function<bool(const OutputBase&)>& recorded) {
  RecordingFrames plan;
  *plan.fixed = board.frames();
  auto placed = [&](std::string_view child) {
    return plan.fixed->link_to(child) != nullptr ||
           std::any_of(plan.moving.begin(), plan.moving.end(), [&](const auto& m) { return m.second.child == child; });
  };
  // 1. Moving frames, all of a component's or none.
  std::map<std::string, bool> complete;
  for (const MovingFrame& m : board.moving_frames()) {
    const auto [it, inserted] = complete.emplace(m.declared_by, true);
    it->second = it->second && recorded(*m.source);
  }
  for (const MovingFrame& m : board.moving_frames()) {
    if (complete[m.declared_by] && !placed(m.child)) plan.moving.emplace_back(m.source, MovingLink{m.parent, m.child});
  }
  // 2. The truth.
  const OutputBase* truth = nullptr;
  for (const Component* c : board.order()) {
    for (const auto& out : c->outputs()) {
      if (truth == nullptr && out->role() == OutputRole::kGroundTruth && recorded(*out)) truth = out.get();
    }
  }
  if (truth != nullptr && !placed(kBaseLinkTruthFrame)) {
    plan.moving.emplace_back(truth, MovingLink{"", std::string(kBaseLinkTruthFrame)});
  }
  // 3. Nothing estimates map -> odom.
  const bool odom_is_map = !placed(kOdomFrame);
  if (odom_is_map) {
    plan.fixed->add(FrameLink{std::string(kMapFrame), std::string(kOdomFrame), Isometry3::Identity(),
                              "the recording (nothing estimates map -> odom)"});
  }
  // 4. Nothing dead-reckons odom -> base_link.
  if (!placed(kBaseLinkFrame)) {
    if (odom_is_map && truth != nullptr) {
      plan.moving.emplace_back(truth, MovingLink{std::string(kOdomFrame), std::string(kBaseLinkFrame)});
    } else {
      plan.fixed->add(FrameLink{std::string(kOdomFrame), std::string(kBaseLinkFrame), Isometry3::Identity(),
                                "the recording (nothing places base_link in odom)"});
    }
  }
  return plan;
}

}  // namespace vtb::record
