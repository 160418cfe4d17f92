#pragma once
// The rectified stereo camera as the stereo detectors and the visual odometry see it.

namespace vtb::perception {

/// The rectified camera: focal length and principal point [px] (square pixels), f x baseline
/// [px m] (the right camera at +baseline along x of the left optical frame; depth z = f B / d).
struct StereoGeometry {
  double fx_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;
  double fb_px_m = 0.0;
  /// Throws InputError unless f > 0 and f B > 0 (finite).
  void validate() const;
};

}  // namespace vtb::perception
