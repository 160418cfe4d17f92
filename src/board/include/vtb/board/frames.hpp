#pragma once
// Frames (ROS REP 105 names). A sample names the frame its data is expressed in; a consumer looks
// the transform it needs up in the board's frame tree instead of repeating a sensor's mount:
//
//   world ── map ── odom ── base_link ──┬── laser_front        (a sensor's mount, its sample frame)
//     │     (fixed)  (moving)  (moving)  ├── camera ── camera_optical
//     └── base_link_truth (moving)       └── ...
//
// Components declare the frames they define (Component::declare_frame, in configure()): every
// simulated sensor its mount (base_link -> <its name>), a camera also its optical frame, the
// simulated rover world -> map (the identity: a simulation's map is its world), playback the fixed
// frames of the recording it plays. The board collects them into one FrameTree after configure();
// components read it through Component::frames() from start() on.
//
// Frames that move (map -> odom from the localization's estimate, odom -> base_link from the dead
// reckoning the localization uses) are declared on the output whose samples carry them
// (Component::declare_moving_frame); only a recording's transform tree holds their values (see
// record/recording_frames.hpp). Lookups go through fixed links only.
//
// T_a_b maps points from frame b into frame a (p_a = T_a_b p_b), as everywhere in vtb.

#include <deque>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "vtb/board/sample.hpp"
#include "vtb/core/geometry.hpp"

namespace vtb {

class OutputBase;

/// The fixed frame of a simulation (the true poses are in it) or of a data set's reference.
inline constexpr std::string_view kWorldFrame = "world";
/// The frame of the global landmark map and of absolute estimates (the Visual GPS fix).
inline constexpr std::string_view kMapFrame = "map";
/// The frame of dead reckoning (odometry poses).
inline constexpr std::string_view kOdomFrame = "odom";
/// The robot body: x forward, y left, z up, at the wheel contacts. Detections are in it.
inline constexpr std::string_view kBaseLinkFrame = "base_link";
/// The true body frame (the ground truth's pose of base_link), child of the truth's frame.
inline constexpr std::string_view kBaseLinkTruthFrame = "base_link_truth";

/// One fixed link of the tree: `child` sits at T_parent_child in `parent`.
struct FrameLink {
  std::string parent;
  std::string child;
  Isometry3 T_parent_child = Isometry3::Identity();
  std::string declared_by;  ///< the component that declared it (for messages)
};

/// A frame that moves: the samples of `source` place `child` in `parent` over time (their pose is
/// T_parent_child at their stamp).
struct MovingFrame {
  std::string parent;
  std::string child;
  const OutputBase* source = nullptr;
  std::string declared_by;
};

/// Fixed frames as a forest of trees (one root per unconnected part). Every frame has at most one
/// parent.
class FrameTree {
 public:
  /// Adds a link. Declaring a child again with the same parent and the same transform is accepted
  /// (and ignored); another parent or transform for it, a link that closes a cycle, an empty name
  /// or parent == child throw InputError naming the frames and who declared them.
  void add(FrameLink link);

  [[nodiscard]] bool contains(std::string_view frame) const;
  /// The link whose child is `frame`; nullptr for a root or a frame not in the tree.
  [[nodiscard]] const FrameLink* link_to(std::string_view frame) const;
  /// T_target_source through the tree. A link given directly is returned exactly as declared.
  /// Throws InputError naming a frame that is not in the tree (listing the frames there are), or
  /// the two frames when they lie in unconnected parts.
  [[nodiscard]] Isometry3 lookup(std::string_view target, std::string_view source) const;

  /// Every frame (parents and children), sorted.
  [[nodiscard]] std::vector<std::string> frames() const;
  /// The links in declaration order.
  [[nodiscard]] const std::vector<FrameLink>& links() const { return links_; }
  [[nodiscard]] bool empty() const { return links_.empty(); }

  /// The links as JSON (the recording's "vtb.frames" metadata): an array of {"parent", "child",
  /// "translation": [x, y, z], "rotation": 3x3 row-major [r00, r01, ..., r22], "declared_by"}.
  /// Doubles are written so that they read back bit-identically.
  [[nodiscard]] nlohmann::json to_json() const;
  /// Reads to_json(); every link gets `declared_by`. Throws InputError on malformed input.
  [[nodiscard]] static FrameTree from_json(const nlohmann::json& links, const std::string& declared_by);

 private:
  /// The chain of links from `frame` up to its root (first: the link to `frame`).
  [[nodiscard]] std::vector<const FrameLink*> chain_to_root(std::string_view frame) const;
  [[noreturn]] void throw_unknown(std::string_view frame) const;

  std::vector<FrameLink> links_;
  std::map<std::string, std::size_t, std::less<>> by_child_;
};

/// T_target_<frame> of samples by their frame, looked up once per frame (the hot path of a
/// detector: one map search per new frame, a pointer comparison per sample after that).
class FrameLookup {
 public:
  explicit FrameLookup(std::string target) : target_(std::move(target)) {}
  /// T_target_source for samples in `source`; throws what FrameTree::lookup throws.
  [[nodiscard]] const Isometry3& T_target(const FrameTree& tree, Frame source);
  [[nodiscard]] const std::string& target() const { return target_; }

 private:
  std::string target_;
  std::deque<std::pair<Frame, Isometry3>> cache_;  // a deque: references stay valid
};

}  // namespace vtb
