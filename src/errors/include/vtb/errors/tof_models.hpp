#pragma once
// Error models of time-of-flight cameras (vtb.TofFrame, from sim.tof_camera): each an
// ErrorModel<TofFrame> (switched off, it forwards its input bit-identically). They work as the
// sensor measures: each pixel's return is the phasor z = A exp(i phi) of the modulated light
// (A its amplitude, phi = 2 pi distance / L its phase, L = c / (2 f) the unambiguous range), so
// light that arrives by other paths (neighbouring pixels, other surfaces) adds phasors and
// shifts the phase. Until error.tof_wrap_around folds them, distances stay unwrapped: a phase
// change dphi becomes distance + L dphi / (2 pi), dphi in (-pi, pi]. A chain in the order of the
// light's path: multipath -> flying pixels -> saturation -> noise -> wrap-around.
//
//   error.tof_multipath       light that reaches a surface by way of another one (one bounce
//                             between the surfaces the camera sees; concave corners)
//   error.tof_flying_pixels   a pixel also gathers some light of its neighbours (lens blur,
//                             crosstalk): at a depth edge its distance lies between the two
//   error.tof_saturation      sunlight (and near bright surfaces) fill the pixel's wells: no
//                             measurement (background suppression, SBI, takes some of it away)
//   error.tof_noise           the four phase samples with shot and read noise: the distance's
//                             noise grows as the amplitude falls and the background rises;
//                             pixels below an amplitude threshold are invalid
//   error.tof_wrap_around     distances beyond the unambiguous range come back as distance mod L

#include <optional>
#include <vector>

#include "vtb/errors/error_model.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::errors {

/// A TofFrame's three images as floats (row-major, width x height), to change and write back.
struct TofPlanes {
  std::uint32_t width = 0, height = 0;
  std::vector<float> distance, amplitude, intensity;
  [[nodiscard]] static TofPlanes of(const TofFrame& frame);
  /// Writes the planes into `frame`'s images (of the same size).
  void store(TofFrame& frame) const;
};

/// The base of the ToF models: checks the frame (InputError naming the component) and hands its
/// planes to apply().
class TofErrorModel : public ErrorModel<TofFrame> {
 public:
  std::optional<TofFrame> process(const Sample<TofFrame>& in) final;

 protected:
  explicit TofErrorModel(const ComponentContext& ctx) : ErrorModel(ctx) {}
  /// Changes the planes; `frame` is the input's (for its intrinsics and modulation).
  virtual void apply(TofPlanes& planes, const TofFrame& frame) = 0;
};

class TofNoise final : public TofErrorModel {
 public:
  explicit TofNoise(const ComponentContext& ctx);
  void start(TimeNs now) override;
  [[nodiscard]] nlohmann::json report() const override;

 private:
  void apply(TofPlanes& planes, const TofFrame& frame) override;
  Param<bool>& shot_ = param<bool>("shot_noise", true).doc("Poisson shot noise of each phase sample's photo-electrons");
  Param<double>& read_sigma_ = param<double>("read_sigma_electrons", 20.0).range(0.0, 1e9)
                                   .doc("σ of the read noise of each phase sample, electrons");
  Param<double>& min_amplitude_ = param<double>("min_amplitude_electrons", 50.0).range(0.0, 1e12)
                                      .doc("pixels whose measured amplitude is lower give no distance (the camera's "
                                           "amplitude threshold)");
  RandomStream noise_rng_;
  std::uint64_t pixels_ = 0, rejected_ = 0;
};

class TofFlyingPixels final : public TofErrorModel {
 public:
  explicit TofFlyingPixels(const ComponentContext& ctx);

 private:
  void apply(TofPlanes& planes, const TofFrame& frame) override;
  Param<double>& mix_ = param<double>("mix", 0.3).range(0.0, 0.9)
                            .doc("fraction of a pixel's light that comes from its 8 neighbours (evenly)");
};

class TofMultipath final : public TofErrorModel {
 public:
  explicit TofMultipath(const ComponentContext& ctx);
  [[nodiscard]] nlohmann::json report() const override;

 private:
  void apply(TofPlanes& planes, const TofFrame& frame) override;
  Param<double>& strength_ = param<double>("strength", 1.0).range(0.0, 100.0)
                                 .doc("factor on the indirect light (1: the one-bounce estimate from the surfaces "
                                      "the camera sees)");
  Param<std::int64_t>& stride_ = param<std::int64_t>("source_stride_px", 4).range(1, 64)
                                     .doc("the surfaces that reflect light onward are taken every this many "
                                          "pixels in each direction (cost falls with its square)");
  Param<std::int64_t>& receiver_stride_ = param<std::int64_t>("receiver_stride_px", 2).range(1, 16)
                                              .doc("the light gathered is computed every this many pixels and "
                                                   "interpolated between them on one surface (1: every pixel)");
  Param<double>& max_albedo_ = param<double>("max_albedo", 1.0).range(0.0, 1.0)
                                   .doc("upper bound of the albedo inferred from a pixel's amplitude");
  std::uint64_t frames_ = 0;
  double shift_sum_m_ = 0.0;
  std::uint64_t shifted_ = 0;
  std::uint64_t receivers_ = 0, gathers_ = 0;
};

class TofSaturation final : public TofErrorModel {
 public:
  explicit TofSaturation(const ComponentContext& ctx);
  [[nodiscard]] nlohmann::json report() const override;

 private:
  void apply(TofPlanes& planes, const TofFrame& frame) override;
  Param<double>& full_well_ = param<double>("full_well_electrons", 5e4).range(1.0, 1e12)
                                  .doc("a phase sample holds at most this many electrons");
  Param<double>& sbi_ = param<double>("sbi_electrons", 0.0).range(0.0, 1e12)
                            .doc("background suppression (SBI): unmodulated electrons removed per sample before "
                                 "they count against the well (0: none)");
  std::uint64_t pixels_ = 0, saturated_ = 0;
};

class TofWrapAround final : public TofErrorModel {
 public:
  explicit TofWrapAround(const ComponentContext& ctx);

 private:
  void apply(TofPlanes& planes, const TofFrame& frame) override;
};

}  // namespace vtb::errors
