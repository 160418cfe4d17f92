#pragma once
// LocalSubmap: the landmarks seen over the last metres of driving, registered by odometry, as one
// local map in the current robot frame. One local map of a sparse scene (a few rocks big enough to
// be in an orbital map) holds too few landmarks to single out a place in a large map; the submap
// gathers the landmarks of the last `length_m` metres, each landmark once however often it was
// seen, so that the candidate search sees the constellation of a whole stretch of the drive.
//
//   move   the odometry increment (robot frame) moves the robot in the submap's odometry frame;
//   add    every sighting of a local map joins the submap landmark of its class within
//          merge_radius_m (the nearest; its position becomes the mean of its sightings, its
//          covariance the latest sighting's), else it is a new landmark;
//   forget landmarks not seen within the last length_m metres, and the oldest beyond
//          max_landmarks;
//   read   the landmarks seen in at least min_sightings local maps, and those of the latest local
//          map, most often seen first (then the most precise), in the current robot frame, each covariance grown by the odometry's drift since
//          it was last seen (drift_per_m x distance, as a 1-sigma per axis).
//
// Deterministic (no randomness, insertion order).

#include <cstddef>
#include <span>
#include <vector>

#include "vtb/core/geometry.hpp"
#include "vtb/localization/observation.hpp"

namespace vtb::localization {

struct SubmapOptions {
  double length_m = 0.0;         ///< metres of driving kept, >= 0 (0 = off: the local map alone)
  double merge_radius_m = 0.5;   ///< a sighting this close to a landmark of its class is that landmark [m], > 0
  double drift_per_m = 0.02;     ///< odometry position drift, 1-sigma per metre driven, >= 0
  std::size_t max_landmarks = 400;  ///< the oldest seen are dropped beyond this, > 0
  /// Landmarks seen in fewer local maps are read only while in the latest one (a detection that
  /// does not repeat is more likely noise), >= 1.
  std::size_t min_sightings = 2;

  /// Throws InputError naming the first bad field ("submap.<field>").
  void validate() const;
};

class LocalSubmap {
 public:
  explicit LocalSubmap(SubmapOptions options = {});

  [[nodiscard]] bool enabled() const { return options_.length_m > 0.0; }
  /// The odometry increment since the previous call (robot frame). Non-finite increments are ignored.
  void move(const Pose2& delta_robot);
  /// A local map taken at the current pose (robot frame).
  void add(std::span<const LocalLandmark> local_map);
  /// The submap in the current robot frame, the most often seen first, then the most
  /// precise (stable).
  [[nodiscard]] std::vector<LocalLandmark> landmarks() const;
  /// Landmarks held (read or not).
  [[nodiscard]] std::size_t size() const { return entries_.size(); }
  /// Metres driven (odometry) since the start.
  [[nodiscard]] double driven_m() const { return driven_m_; }
  void clear();
  [[nodiscard]] const SubmapOptions& options() const { return options_; }

 private:
  struct Entry {
    LocalLandmark landmark;   // odometry frame: position = mean of the sightings, latest covariance
    double sum_x = 0.0, sum_y = 0.0, sum_diameter = 0.0, sum_height = 0.0;
    std::size_t sightings = 0, sized = 0, heighted = 0;
    double last_seen_m = 0.0;  // driven_m_ when last seen
    std::size_t last_local_map = 0;  // add() count when last seen
  };
  void forget();

  SubmapOptions options_;
  Pose2 robot_;  // in the odometry frame
  double driven_m_ = 0.0;
  std::size_t local_maps_ = 0;  // add() calls
  std::vector<Entry> entries_;
};

}  // namespace vtb::localization
