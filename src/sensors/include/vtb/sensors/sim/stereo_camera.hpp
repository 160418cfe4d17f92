#pragma once
// sim.stereo_camera: a calibrated stereo pair on one mount, both exposures rendered at the same
// instant from the same rover pose (CameraRenderer, as sim.camera: Embree rays on oneTBB, bytes
// independent of the thread count). The left camera is the component's frame (its name); the
// right camera sits `baseline_m` to its right (-y of the sensor frame) with parallel axes, in
// frame "<name>_right"; each has its optical frame "<frame>_optical". Both share the intrinsics
// and the radial-tangential distortion (k1, k2, p1, p2, k3), which is rendered ray by ray and
// carried by the images (Image::distortion), so perception.stereo_disparity can rectify the pair
// from the images and the frame tree alone.
//
// The surfaces carry a procedural albedo texture (texture_contrast, on by default here) that is
// the same from both cameras, so the pair can be matched. Truth images of the left camera, for
// scoring: depth (32FC1, m) and object ids (32SC1, the catalogue id per pixel).

#include "vtb/sensors/sim/camera.hpp"

namespace vtb::sim {

class StereoCamera final : public CameraSensor {
 public:
  explicit StereoCamera(const ComponentContext& ctx);
  void configure() override;
  void tick(TimeNs now) override;
  [[nodiscard]] nlohmann::json report() const override;

  struct Pair {
    CameraRenderer::Frame left, right;
  };
  /// Both frames from the left camera's pose T_world_left (sensor frame; tests, benchmarks).
  [[nodiscard]] Pair render_from(const Isometry3& T_world_left) const;
  /// The right camera's sensor frame in the left one's: (0, -baseline, 0), no rotation.
  [[nodiscard]] Isometry3 T_left_right() const;
  [[nodiscard]] std::string right_frame() const { return name() + "_right"; }

 protected:
  [[nodiscard]] CameraIntrinsics intrinsics() const override;

 private:
  Output<Image>& left_ = output<Image>("left", "the left image (mono8 or rgb8)");
  Output<Image>& right_;
  Output<Image>& depth_ = output<Image>("depth", "truth: depth of the left image along its optical axis, 32FC1 in m");
  Output<Image>& object_id_ = output<Image>("object_id", "truth: object id per pixel of the left image, 32SC1");
  Param<double>& baseline_ = param<double>("baseline_m", 0.3).unit("m").range(1e-3, 100.0)
                                 .doc("distance between the two cameras' centres");
  Param<double>& fy_ = param<double>("fy_px", 0.0).unit("px").range(0.0, 1e6)
                           .doc("vertical focal length in pixels; 0: as the horizontal one");
  Param<double>& k1_ = param<double>("k1", 0.0).range(-10.0, 10.0).doc("radial distortion k1 (both cameras)");
  Param<double>& k2_ = param<double>("k2", 0.0).range(-10.0, 10.0).doc("radial distortion k2");
  Param<double>& p1_ = param<double>("p1", 0.0).range(-1.0, 1.0).doc("tangential distortion p1");
  Param<double>& p2_ = param<double>("p2", 0.0).range(-1.0, 1.0).doc("tangential distortion p2");
  Param<double>& k3_ = param<double>("k3", 0.0).range(-10.0, 10.0).doc("radial distortion k3");
  std::uint64_t pairs_ = 0;
  double render_s_ = 0.0;
};

}  // namespace vtb::sim
