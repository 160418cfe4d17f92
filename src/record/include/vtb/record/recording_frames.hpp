#pragma once
// The transform tree of a recording (foxglove.FrameTransforms, ROS REP 105):
//
//   world ── map ── odom ── base_link ── <sensor> (── <camera>_optical)
//     └── base_link_truth
//
// Fixed links: every frame the board's components declared (sensor mounts, world -> map of a
// simulation, the frames playback brings from a recording). Moving links: from the samples of
// recorded outputs. The rules, in order (docs/frames.md):
//  1. A component's moving frames (Component::declare_moving_frame) are written when every one of
//     its sources is recorded, else none of them: the Visual GPS's map -> odom is meaningful only
//     with the odometry it used for odom -> base_link. A child placed already is not placed again
//     (the first declaration wins).
//  2. The first recorded ground-truth output (OutputRole::kGroundTruth) places base_link_truth in
//     its samples' frame (world in a simulation, map for a data set's reference).
//  3. When nothing places odom: map -> odom is the identity (fixed): nothing estimates it, so the
//     map frame is the odometry frame (a simulation's odometry starts at the true pose).
//  4. When nothing places base_link: with rule 3 in force and a recorded truth, odom -> base_link
//     is the truth (base_link then is where the robot is; world = map = odom); otherwise the
//     identity (fixed).
// So every recording that has a view gets one connected tree, and every view's frame_id lies in it.

#include <functional>
#include <memory>
#include <vector>

#include "vtb/board/board.hpp"
#include "vtb/board/frames.hpp"
#include "vtb/record/foxglove.hpp"

namespace vtb::record {

struct RecordingFrames {
  std::shared_ptr<FrameTree> fixed = std::make_shared<FrameTree>();  ///< the board's fixed frames + rules 3, 4
  std::vector<std::pair<const OutputBase*, MovingLink>> moving;       ///< rules 1, 2, 4, in order
  /// The moving links the samples of `output` carry.
  [[nodiscard]] std::vector<MovingLink> moving_of(const OutputBase& output) const;
};

/// The transform tree of a recording of `board` in which exactly the outputs for which `recorded`
/// is true are recorded.
[[nodiscard]] RecordingFrames plan_recording_frames(const Board& board,
                                                    const std::function<bool(const OutputBase&)>& recorded);

}  // namespace vtb::record
