#include "vtb/errors/register.hpp"

#include "vtb/board/registry.hpp"
#include "vtb/board/scenario.hpp"
#include "vtb/errors/image_models.hpp"
#include "vtb/errors/scan_models.hpp"
#include "vtb/errors/sensor_models.hpp"
#include "vtb/errors/timing.hpp"
#include "vtb/errors/tof_models.hpp"

namespace vtb::errors {

namespace {
template <Payload T>
void add_timing(Registry& r, const std::string& suffix) {
  r.add_component<Timing<T>>(
      "error.timing." + suffix, ComponentKind::kErrorModel,
      "Latency (delivery and, by default, stamps delayed by latency_s; delivered on a periodic grid of rate_hz), "
      "Gaussian stamp jitter and random sample drops for " + std::string(PayloadTraits<T>::name) + " samples.");
}
}  // namespace

void register_error_models(Registry& r) {
  r.add_component<RangeNoise>(
      "error.range_noise", ComponentKind::kErrorModel,
      "Laser range noise: white noise per beam with σ = sigma_m + sigma_per_m·range, bias, Gauss–Markov drift and "
      "random walk shared by the scan, quantization.");
  r.add_component<RangeLimits>("error.range_limits", ComponentKind::kErrorModel,
                               "Laser minimum/maximum range (invalidate or clamp) and maximum incidence angle.");
  r.add_component<BeamDropout>("error.beam_dropout", ComponentKind::kErrorModel,
                               "Random loss of single beams, and bursts of whole-scan loss (rate, mean duration).");
  r.add_component<WindowDirt>(
      "error.window_dirt", ComponentKind::kErrorModel,
      "Dirt on the sensor window: a persistent azimuth-elevation occlusion mask (blotches drawn at start, growing "
      "over time, plus fixed sectors); blocked beams return nothing or a return from the window.");
  r.add_component<ReflectivityErrors>(
      "error.reflectivity", ComponentKind::kErrorModel,
      "Return probability and range noise from each beam's reflectivity and incidence angle: dark and grazing "
      "surfaces return less often and noisier.");
  r.add_component<ClassNoise>("error.class_noise", ComponentKind::kErrorModel,
                              "Range noise σ and dropout probability per hit class (ground, rock, tree, clutter, other).");
  r.add_component<MedianFilter>("error.median_filter", ComponentKind::kErrorModel, "Median of the ranges over neighbouring beams of a row.");
  r.add_component<MovingAverage>("error.moving_average", ComponentKind::kErrorModel, "Mean of the ranges over neighbouring beams of a row.");
  r.add_component<MixedPixels>(
      "error.mixed_pixels", ComponentKind::kErrorModel,
      "Mixed-pixel artefacts: at a depth discontinuity a beam returns a range between foreground and background.");
  r.add_component<ScalarNoise>("error.scalar_noise", ComponentKind::kErrorModel,
                               "The full noise model (white, density, bias, Gauss–Markov drift, random walk, "
                               "quantization) on a scalar.");
  r.add_component<GpsErrors>("error.gps", ComponentKind::kErrorModel,
                             "GPS white noise and drift, outages (rate, mean duration) and multipath jumps.");
  r.add_component<CompassErrors>("error.compass", ComponentKind::kErrorModel,
                                 "Compass noise, bias, drift, bias steps and a sinusoidal disturbance.");
  r.add_component<OdometryErrors>(
      "error.odometry", ComponentKind::kErrorModel,
      "Odometry scale error and heading-rate bias (plus noise) on v and ω, with the pose re-integrated from them.");
  r.add_component<ImuErrors>("error.imu", ComponentKind::kErrorModel,
                             "IMU noise per axis: white noise density, bias, bias instability (Gauss–Markov), "
                             "random walk, quantization for gyro and accelerometer.");
  r.add_component<ImageNoise>("error.image_noise", ComponentKind::kErrorModel,
                              "Camera shot noise (Poisson in the photo-electrons of a full well) and read noise, on "
                              "linear intensities.");
  r.add_component<Exposure>("error.exposure", ComponentKind::kErrorModel,
                            "Camera exposure: gain on the linear intensity and a black level, clipped to the byte range.");
  r.add_component<Vignetting>("error.vignetting", ComponentKind::kErrorModel,
                              "Radial fall-off of the light towards the image corners.");
  r.add_component<Blur>("error.blur", ComponentKind::kErrorModel,
                        "Defocus (disc kernel) and linear motion blur of the light in the image.");
  r.add_component<LensDistortion>(
      "error.lens_distortion", ComponentKind::kErrorModel,
      "The ideal image warped by radial-tangential lens distortion (k1, k2, p1, p2, k3); the image then carries the "
      "coefficients, so rectification undoes them.");
  r.add_component<LensDirt>("error.lens_dirt", ComponentKind::kErrorModel,
                            "Dust and dirt on the lens: persistent soft blotches that take away light.");
  r.add_component<PixelDefects>("error.pixel_defects", ComponentKind::kErrorModel,
                                "Dead (black) and hot (white) pixels at places fixed for the run.");
  r.add_component<Jpeg>("error.jpeg", ComponentKind::kErrorModel,
                        "JPEG compression artefacts: the image encoded and decoded at a quality.");
  r.add_component<TofMultipath>(
      "error.tof_multipath", ComponentKind::kErrorModel,
      "Time-of-flight multipath: light that reaches a surface by way of another surface the camera sees (one bounce, "
      "Lambertian, albedo from the amplitude) adds its longer path's phasor; distances grow near concave corners.");
  r.add_component<TofFlyingPixels>(
      "error.tof_flying_pixels", ComponentKind::kErrorModel,
      "Time-of-flight flying pixels: each pixel gathers a fraction of its neighbours' light (phasors added), so at a "
      "depth edge it measures a distance between foreground and background.");
  r.add_component<TofSaturation>(
      "error.tof_saturation", ComponentKind::kErrorModel,
      "Time-of-flight saturation: a pixel whose fullest phase sample (signal plus sunlight, less background "
      "suppression) exceeds the full well gives no distance.");
  r.add_component<TofNoise>(
      "error.tof_noise", ComponentKind::kErrorModel,
      "Time-of-flight noise: the four phase samples with shot and read noise, so the distance noise grows as the "
      "amplitude falls and the background light rises; pixels below an amplitude threshold give no distance.");
  r.add_component<TofWrapAround>(
      "error.tof_wrap_around", ComponentKind::kErrorModel,
      "Time-of-flight wrap-around: distances beyond the unambiguous range c / (2 f) of the modulation come back as "
      "distance modulo that range.");
  add_timing<Image>(r, "image");
  add_timing<TofFrame>(r, "tof");
  add_timing<LaserScan>(r, "laser_scan");
  add_timing<Odometry>(r, "odometry");
  add_timing<ImuSample>(r, "imu");
  add_timing<GpsFix>(r, "gps");
  add_timing<CompassHeading>(r, "compass");
  add_timing<SunDirection>(r, "sun_direction");
  add_timing<Inclination>(r, "inclination");
  add_timing<Scalar>(r, "scalar");
  add_timing<Vector3>(r, "vector3");
  add_timing<Pose2DWithCovariance>(r, "pose2d");
  add_timing<Pose3DWithCovariance>(r, "pose3d");
}

std::size_t disable_error_models(Scenario& scenario, const Registry& registry) {
  std::size_t n = 0;
  for (const auto& c : scenario.components) {
    if (registry.kind_of(c.type) == ComponentKind::kErrorModel) {
      add_override(scenario, c.name + ".enabled=false");
      ++n;
    }
  }
  return n;
}

}  // namespace vtb::errors
