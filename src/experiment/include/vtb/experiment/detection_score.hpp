#pragma once
// experiment.detection_score: scores one detector's landmarks against the simulation truth.
//
// Inputs: `detections` (trigger; LandmarkObservations in base_link), `truth` (passive; the
// rover's true pose, rover.truth — wired automatically by the robot section), `scan` (passive,
// optional; the IDEAL scan of the detector's laser), `object_id` (passive, optional; a camera's
// truth id image, for a stereo detector). The catalogue is the world's. The scan's
// sensor mount is looked up in the board's frame tree by the scan sample's frame (T_base_sensor),
// never repeated as parameters.
//
// Definitions, per detections sample ("frame"), for every scored class k (param `classes`):
//  - Detections are put into the world frame with the full true pose of the base:
//    p = horizontal part of T_world_base·(x_m, y_m, h). `detection_height` says where h is:
//    "base": h = 0, on the base plane (a rock detector's ground-level centres); "scan": h = the
//    z of the scan's sensor in base_link (a 2D tree detector cuts the trunks at the laser's
//    height; a tilted base then moves the point sideways, as it moved the laser; needs `scan`).
//    Detections of classes not scored are counted and ignored.
//  - Candidates: catalogue landmarks of class k.
//  - Visible set V_k: candidates with diameter >= min_diameter_m, horizontal distance to the
//    robot <= max_range_m, and — when `scan` is connected — hit by at least min_beams beams of the
//    ideal scan with the same stamp (object_id == the landmark's id); for a camera's detections,
//    when `object_id` (the camera's 32SC1 truth image) is connected instead, shown on at least
//    min_pixels pixels of the id image with the same stamp. With min_hit_height_m > 0,
//    only beams that hit the landmark at least that high above its catalogue position (rocks:
//    the ground under the centre) count; the hit points are placed in the world with the truth
//    pose and the scan sensor's mount. A rock whose only hits are at its foot cannot be told from
//    the ground, so it is not counted as in view.
//  - Matching: all (detection, candidate) pairs of class k with distance <= gate_m, in increasing
//    distance (ties: detection order, then id), assigned greedily one-to-one.
//  - A detection matched to a visible landmark is a true positive (TP); matched to a candidate
//    that is not visible (too small, too far, not enough beams) it is ignored (neither TP nor FP);
//    unmatched it is a false positive (FP). A visible landmark without a detection is a false
//    negative (FN).
//  Over the run: precision_k = TP/(TP+FP), recall_k = TP/(TP+FN) (null while undefined: no
//  detections / no visible landmarks), position_rmse_k = sqrt(mean over TPs of the horizontal
//  distance² between detection and landmark), diameter_rmse_k = sqrt(mean over TPs of
//  (detected − true diameter)²), truth_id_agreement_k = fraction of TPs whose truth_id equals the
//  matched landmark's id (a check of the matching, not used by it).
// report(): {"metrics": {"<prefix>_precision_<k>", "<prefix>_recall_<k>",
// "<prefix>_position_rmse_<k>_m", "<prefix>_diameter_rmse_<k>_m"}, "classes": {k: counts...},
// "frames", ...}; prefix defaults to the component name.

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "vtb/board/component.hpp"
#include "vtb/board/frames.hpp"
#include "vtb/board/types.hpp"
#include "vtb/core/geometry.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/sensors/types.hpp"
#include "vtb/world/landmarks.hpp"

namespace vtb::experiment {

/// Where the detections lie in height in base_link (see above).
enum class DetectionHeight {
  kBase,  ///< "base": on the base plane, z = 0
  kScan,  ///< "scan": at the z of the scan's sensor in base_link
};
/// "base" | "scan"; throws InputError otherwise.
[[nodiscard]] DetectionHeight parse_detection_height(const std::string& name);

struct DetectionScoreOptions {
  std::vector<std::string> classes{"tree"};  // scored landmark classes (world class names)
  double gate_m = 1.0;            // largest detection-to-landmark distance of a match
  std::int64_t min_beams = 3;     // ideal-scan beams that make a landmark visible
  std::int64_t min_pixels = 50;   // truth id-image pixels that make a landmark visible
  double min_diameter_m = 0.0;    // smaller landmarks are never "visible"
  double max_range_m = 30.0;      // farther landmarks are never "visible"
  DetectionHeight detection_height = DetectionHeight::kBase;  // base_link z of the detections
  double min_hit_height_m = 0.0;  // beams count for visibility only this high on the landmark
  /// Upper edges of range bands (ascending, m): each class is also scored per band of the range
  /// from the robot (of the landmark for hits and misses, of the detection for false ones); the
  /// last band reaches to max_range_m. Empty: no bands.
  std::vector<double> range_bands_m;
  void validate() const;
};

/// The ideal scan of a frame and where its sensor sits on the base.
struct IdealScan {
  const LaserScan& scan;
  const Isometry3& T_base_sensor;
};

/// The truth object-id image (32SC1) of the camera a frame's detections came from.
struct IdealImage {
  const Image& object_ids;
};

/// Running counts of one class.
struct ClassScore {
  std::uint64_t true_positives = 0;
  std::uint64_t false_positives = 0;
  std::uint64_t false_negatives = 0;
  std::uint64_t ignored = 0;  // matched to a landmark that is not visible
  std::uint64_t truth_id_agree = 0;
  double sum_sq_position_m2 = 0.0;
  double sum_sq_diameter_m2 = 0.0;
  [[nodiscard]] std::optional<double> precision() const;
  [[nodiscard]] std::optional<double> recall() const;
  [[nodiscard]] std::optional<double> position_rmse_m() const;
  [[nodiscard]] std::optional<double> diameter_rmse_m() const;
};

/// The scoring itself, without the board (tests).
class DetectionScorer {
 public:
  DetectionScorer(const world::LandmarkCatalogue& catalogue, DetectionScoreOptions config);

  /// Scores one frame. `T_world_base`: the true pose of the base. `ideal`: nullptr = visibility
  /// by size and range only (and then detection_height must be kBase: an InputError otherwise).
  /// `image` (with `ideal` null): visibility from a camera's truth id image instead of a scan.
  void add_frame(const LandmarkObservations& detections, const Isometry3& T_world_base, const IdealScan* ideal,
                 const IdealImage* image = nullptr);

  [[nodiscard]] const std::map<std::string, ClassScore>& scores() const { return scores_; }
  /// Per class, the scores per range band (empty without bands).
  [[nodiscard]] const std::map<std::string, std::vector<ClassScore>>& band_scores() const { return band_scores_; }
  [[nodiscard]] std::uint64_t frames() const { return frames_; }
  [[nodiscard]] std::uint64_t unscored_detections() const { return unscored_; }
  [[nodiscard]] std::uint64_t invalid_detections() const { return invalid_; }
  /// {"metrics": {...}, "classes": {...}, "frames": n, ...} with metric names "<prefix>_...".
  [[nodiscard]] nlohmann::json report(const std::string& prefix) const;

 private:
  [[nodiscard]] std::vector<std::size_t> candidates_near(const Vec2& p, double radius) const;
  /// The landmarks whose ids occur at least `min_count` times in ids_ (and qualify), ascending.
  template <class Qualifies>
  void visible_from_ids(std::int64_t min_count, const Qualifies& qualifies, std::vector<std::size_t>& visible);

  DetectionScoreOptions config_;
  std::vector<world::Landmark> landmarks_;              // of the scored classes
  std::vector<std::string> class_of_;                   // class name per landmark
  std::unordered_map<std::uint32_t, std::size_t> index_of_id_;
  std::unordered_map<std::int64_t, std::vector<std::size_t>> grid_;  // 5 m cells
  std::map<std::string, ClassScore> scores_;
  std::map<std::string, std::vector<ClassScore>> band_scores_;
  [[nodiscard]] ClassScore* band(const std::string& cls, double range_m);
  std::uint64_t frames_ = 0;
  std::uint64_t unscored_ = 0;
  std::uint64_t invalid_ = 0;
  std::vector<std::uint32_t> ids_;  // scratch
};

class DetectionScore final : public Component {
 public:
  explicit DetectionScore(const ComponentContext& ctx);
  void configure() override;
  void start(TimeNs start_time) override;
  void react(TimeNs now) override;
  [[nodiscard]] nlohmann::json report() const override;

 private:
  Input<LandmarkObservations>& detections_ =
      input<LandmarkObservations>("detections", InputKind::kTrigger, "a detector's landmarks in base_link");
  Input<Pose3DWithCovariance>& truth_ = input<Pose3DWithCovariance>(
      "truth", InputKind::kPassive, "true pose of the rover base (connect rover.truth; the robot section does it)", 1024);
  Input<LaserScan>& scan_ = input<LaserScan>(
      "scan", InputKind::kPassive, "optional: the ideal scan the detections came from (decides what was in view)", 16);
  Param<std::string>& classes_;
  Param<double>& gate_;
  Input<Image>& object_id_ = input<Image>(
      "object_id", InputKind::kPassive, "optional: the camera's truth object-id image (32SC1) the detections came from", 16);
  Param<std::int64_t>& min_beams_;
  Param<std::int64_t>& min_pixels_;
  Param<double>& min_diameter_;
  Param<double>& max_range_;
  Param<std::string>& detection_height_;
  Param<double>& min_hit_height_;
  Param<std::vector<double>>& range_bands_;
  Param<std::string>& prefix_;
  std::optional<DetectionScorer> scorer_;
  DetectionHeight height_ = DetectionHeight::kBase;
  FrameLookup mounts_{std::string(kBaseLinkFrame)};
  std::deque<Sample<LaserScan>> scans_;
  std::deque<Sample<Image>> images_;
  std::uint64_t frames_without_truth_ = 0;
  std::uint64_t frames_without_scan_ = 0;
  std::uint64_t frames_without_image_ = 0;
};

}  // namespace vtb::experiment
