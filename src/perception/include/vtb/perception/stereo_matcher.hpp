#pragma once
// Dense disparity of a rectified stereo pair by semi-global matching (OpenCV StereoSGBM), and its
// score against a ground-truth disparity (the Middlebury bad-pixel rates).
//
// The stage, in order:
//   1. Both images padded on the left by min_disparity + num_disparities columns (edge pixels
//      repeated), so that the matcher searches every column: OpenCV's SGBM leaves that many first
//      columns without an estimate, which on a 450-px Middlebury image is a seventh of the
//      picture (pad_left; the padding is cropped off again).
//   2. SGBM (mode, block size, P1/P2 smoothness, uniqueness, speckle filter), with OpenCV's own
//      left-right consistency check (disp12MaxDiff: the right image's disparity is taken from the
//      same cost volume, and a pixel whose two disparities differ by more than lr_max_diff_px has
//      no estimate). Disparities to 1/16 px (SGBM's parabola fit) or, with subpixel off, rounded
//      to whole pixels. A pixel whose block has less texture than min_texture (the mean absolute
//      horizontal gradient of the left image) has no estimate: SGBM gives a blank surface
//      disparity 0, as if it were at infinity, and calls it matched.
//   3. Optional hole filling: a pixel without an estimate takes the smaller (farther) of the
//      nearest estimates to its left and right on its row (occluded pixels belong to the
//      background); `valid` keeps the matched pixels apart from the filled ones.
//
// Disparity convention: d = x_left - x_right >= 0 for the left image's pixel; depth z = f B / d.

#include <opencv2/core.hpp>
#include <string>

namespace vtb::perception {

struct StereoMatcherOptions {
  std::string mode = "3way";       ///< SGBM's path scheme: "sgbm" (5 paths), "hh" (8 paths, full cost volume), "3way"
  int min_disparity_px = 0;        ///< smallest disparity searched
  int num_disparities = 64;        ///< disparities searched: a positive multiple of 16
  int block_size = 3;              ///< odd matching block side, 1..11
  double p1 = 8.0;                 ///< smoothness penalty for a 1-px disparity change, per channel and block pixel
  double p2 = 32.0;                ///< penalty for larger changes, per channel and block pixel (> p1)
  int pre_filter_cap = 63;         ///< clip of the x-derivative prefilter, 1..63
  int uniqueness_percent = 10;     ///< best cost must beat the second best by this margin
  int speckle_window_px = 100;     ///< connected regions smaller than this are removed (0: no speckle filter)
  int speckle_range_px = 2;        ///< disparity variation inside one speckle region
  double min_texture = 0.5;        ///< mean |d/dx| of the left image over the block, grey levels; below: no estimate
  bool lr_check = true;            ///< left-right consistency check
  int lr_max_diff_px = 1;          ///< largest left-right difference kept, px (>= 0)
  bool subpixel = true;            ///< 1/16-px disparities; off: whole pixels
  bool pad_left = true;            ///< pad the images so that the first columns are matched too
  bool fill_holes = true;          ///< fill pixels without an estimate from their row's background

  /// Throws InputError naming the field.
  void validate() const;
};

struct Disparity {
  cv::Mat disparity;  ///< CV_32F, px; NaN where there is no estimate (with fill_holes: only rows without any)
  cv::Mat valid;      ///< CV_8U, 255 where matched and consistent, 0 where filled or without an estimate
};

/// The stage with fixed options (OpenCV's matcher is made per call: that is cheap, and its
/// buffers are per call anyway, so one StereoMatcher serves several threads).
class StereoMatcher {
 public:
  /// Throws InputError for invalid options.
  explicit StereoMatcher(StereoMatcherOptions options);

  /// The disparity of `left` (rectified, CV_8UC1 or CV_8UC3, the same size and type as `right`).
  /// Throws InputError for empty images, different sizes or types, or an unsupported type.
  [[nodiscard]] Disparity match(const cv::Mat& left, const cv::Mat& right) const;

  [[nodiscard]] const StereoMatcherOptions& options() const { return options_; }

 private:
  StereoMatcherOptions options_;
};

/// Middlebury bad-pixel rates of a disparity against a ground truth of the same size (both CV_32F,
/// px; gt <= 0 or NaN = unknown). A pixel is bad when it has no estimate (NaN) or differs from the
/// ground truth by more than `threshold_px`. Non-occluded pixels are derived from the ground truth
/// itself: a pixel is occluded when its position in the right image (x - d) lies outside the
/// image or is taken by a nearer pixel of the same row (one to its right landing within half a
/// pixel of it or further left).
struct DisparityScore {
  double bad_all = 0.0;        ///< fraction of the ground-truth pixels that are bad
  double bad_nonocc = 0.0;     ///< the same over the non-occluded ones
  double coverage = 0.0;       ///< fraction of the ground-truth pixels with an estimate
  std::size_t gt_pixels = 0;   ///< pixels with a ground truth
  std::size_t nonocc_pixels = 0;
};
[[nodiscard]] DisparityScore score_disparity(const cv::Mat& disparity, const cv::Mat& gt, double threshold_px = 1.0);

/// The occlusion mask of a ground-truth disparity (CV_8U, 255 = occluded in the right image), as
/// score_disparity uses it.
[[nodiscard]] cv::Mat occlusion_from_gt(const cv::Mat& gt);

/// An 8-bit image file as grey (CV_8UC1) or colour (CV_8UC3, BGR); InputError naming the file
/// when it cannot be read.
[[nodiscard]] cv::Mat read_stereo_image(const std::string& path, bool colour);
/// A disparity file as CV_32F px: a single-channel image (8/16-bit PNG or PGM, float TIFF or
/// PFM) whose values are `scale` times the disparity (Middlebury: x4, x8, x16; KITTI: x256);
/// 0 = unknown, as NaN-free float <= 0. InputError naming the file when it cannot be read.
[[nodiscard]] cv::Mat read_disparity(const std::string& path, double scale);
/// Writes a disparity (CV_32F, NaN = none): ".pfm" as float (NaN kept), ".png" as 16-bit
/// KITTI-style (round(256 d), 0 = none). Written to a temporary file and renamed into place.
void write_disparity(const std::string& path, const cv::Mat& disparity);

/// A disparity image (CV_32F px, NaN = none) colour-mapped for people (BGR): turbo from 0 to the
/// 99th percentile of the matched disparities (at most `max_disparity`), darker where `valid`
/// (CV_8U) is 0 (filled), black where there is no estimate.
[[nodiscard]] cv::Mat disparity_view(const cv::Mat& disparity, const cv::Mat& valid, double max_disparity);

}  // namespace vtb::perception
