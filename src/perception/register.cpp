#include "vtb/perception/register.hpp"

#include "vtb/board/registry.hpp"
#include "vtb/perception/merge_landmarks.hpp"
#include "vtb/perception/rock_detector.hpp"
#include "vtb/perception/stereo_disparity.hpp"
#include "vtb/perception/stereo_rock_detector.hpp"
#include "vtb/perception/stereo_tree_detector.hpp"
#include "vtb/perception/stereo_vo_component.hpp"
#include "vtb/perception/tree_detector.hpp"

namespace vtb {

void register_perception_types(Registry& registry) {
  registry.add_component<perception::LaserTreeDetector>(
      "perception.laser_tree_detector", ComponentKind::kPerception,
      "Tree trunks in a 2D laser scan: segments at range discontinuities (break distance growing with range), "
      "circle fit per segment (algebraic, then geometric Gauss-Newton), rejection by diameter, fit residual, point "
      "count and arc; trunk centres with diameter and covariance in base_link (the laser's mount comes from the "
      "frame tree, by the scan's frame).");
  registry.add_component<perception::LaserRockDetector>(
      "perception.laser_rock_detector", ComponentKind::kPerception,
      "Rocks in a 3D or tilted 2D laser scan: points into base_link by the laser's mount (from the frame tree, by "
      "the scan's frame), a local ground "
      "plane per cell from the lowest points (lower envelope), points above it clustered on a grid, PCA ellipse "
      "footprint, diameter, height and centre, rejection by size.");
  registry.add_component<perception::StereoDisparity>(
      "perception.stereo_disparity", ComponentKind::kPerception,
      "Dense disparity of a stereo pair by semi-global matching (OpenCV StereoSGBM): rectified first when a "
      "calibration is given, images padded so that every column is matched, left-right consistency check, "
      "speckle filter, 1/16-px disparities, holes filled from the background of their row; disparity, validity "
      "and depth images.");
  registry.add_component<perception::StereoVoComponent>(
      "perception.stereo_vo", ComponentKind::kPerception,
      "Stereo visual odometry as a virtual sensor: corners of a keyframe matched along their rows and triangulated, "
      "tracked by pyramidal Lucas-Kanade, the pose by PnP + RANSAC and Gauss-Newton with covariance; base_link's "
      "motion per pair, its composed pose and planar odometry; a lost state when too few features are tracked.");
  registry.add_component<perception::StereoTreeDetector>(
      "perception.stereo_tree_detector", ComponentKind::kPerception,
      "Tree trunks in a disparity image: regions of nearly constant disparity, kept when tall and narrow (median "
      "row width over height); bearing from the column, range from the median disparity, diameter from the width; "
      "trunk centres with covariance from the disparity and column uncertainty in base_link.");
  registry.add_component<perception::StereoRockDetector>(
      "perception.stereo_rock_detector", ComponentKind::kPerception,
      "Rocks in a disparity image: unknown disparities take the largest of their block (occlusion borders go to "
      "the foreground), Sobel edges of the disparity, contours of similar depth taken nearest first, an ellipse "
      "fitted to each, range from the median depth inside it, diameter and height from it; rock centres with "
      "covariance from the disparity and column uncertainty in base_link.");
  registry.add_component<perception::MergeLandmarks>(
      "perception.merge_landmarks", ComponentKind::kPerception,
      "One local landmark map from several detectors: all detections published on inputs a-d in one instant, "
      "as one sample stamped with that instant (base_link).");
}

}  // namespace vtb
