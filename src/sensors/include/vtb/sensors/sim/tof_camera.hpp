#pragma once
// sim.tof_camera: a low-resolution time-of-flight depth camera (continuous-wave, phase-measuring,
// as the PMD cameras) from the same scene and rays as sim.camera (CameraRenderer: Embree on
// oneTBB, bytes independent of the thread count). Each frame (vtb.TofFrame) holds the ideal
// radial distance per pixel, the amplitude of the modulated signal and the intensity (signal
// offset plus sun and sky light), in photo-electrons, with the radiometry of TofShading. The
// ideal camera has no noise and no unambiguous range; the error models error.tof_* add what a real
// one does (noise that grows as the amplitude falls, flying pixels, multipath, wrap-around,
// sunlight saturation; vtb/errors/tof_models.hpp).
//
// Frames: the frame is published in the camera's frame (its name, on base_link); its pixel axes
// are the optical frame "<name>_optical", as a camera's.

#include <optional>

#include "vtb/sensors/sim/camera.hpp"

namespace vtb::sim {

class TofCamera final : public MountedSensor {
 public:
  explicit TofCamera(const ComponentContext& ctx);
  void configure() override;
  void tick(TimeNs now) override;
  [[nodiscard]] nlohmann::json report() const override;

  [[nodiscard]] TofShading shading() const;
  /// One frame from an explicit sensor pose (tests, benchmarks).
  [[nodiscard]] TofFrame render_from(const Isometry3& T_world_sensor) const;

 private:
  Output<TofFrame>& frame_ = output<TofFrame>("frame", "distance, amplitude and intensity images (vtb.TofFrame)");
  Param<std::int64_t>& width_ = param<std::int64_t>("width_px", 160).range(1, 4096).doc("image width");
  Param<std::int64_t>& height_ = param<std::int64_t>("height_px", 120).range(1, 4096).doc("image height");
  Param<double>& hfov_ = param<double>("hfov_rad", 0.6981317007977318).unit("rad").range(0.01, 3.1)
                             .doc("horizontal field of view (square pixels)");
  Param<double>& near_ = param<double>("near_m", 0.1).unit("m").range(0.0, 1e4).doc("nearer surfaces are not seen");
  Param<double>& far_ = param<double>("far_m", 40.0).unit("m").range(1e-3, 1e5)
                            .doc("farther surfaces return nothing (the signal is lost in the noise long before)");
  Param<double>& modulation_ = param<double>("modulation_hz", 20e6).unit("Hz").range(1e5, 1e10)
                                   .doc("modulation frequency of the emitter; unambiguous range c / (2 f)");
  Param<double>& emitter_ = param<double>("emitter_electrons", 5e4).range(0.0, 1e12)
                                .doc("amplitude (photo-electrons per sample) of a white Lambertian surface at 1 m "
                                     "facing the camera: emitter power x integration time x optics");
  Param<double>& sun_electrons_ = param<double>("sun_electrons", 1e4).range(0.0, 1e12)
                                      .doc("background (photo-electrons per sample) of full sun on a white Lambertian "
                                           "surface facing it, through the camera's optical filter");
  Param<double>& ambient_ = param<double>("ambient", 0.2).range(0.0, 10.0).doc("sky light on every surface, relative to the sun");
  Param<bool>& shadows_ = param<bool>("shadows", true).doc("cast shadows of the sun (one more ray per sunlit pixel)");
  SunParams sun_ = declare_sun();
  std::optional<CameraRenderer> renderer_;
  const world::World* world_ = nullptr;
  std::uint64_t frames_ = 0;
  std::uint64_t pixels_ = 0;
  std::uint64_t returns_ = 0;
  double render_s_ = 0.0;
};

}  // namespace vtb::sim
