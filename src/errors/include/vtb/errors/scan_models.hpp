#pragma once
// Error models on laser scans (vtb.LaserScan in, vtb.LaserScan out). Each is registered as
// error.<name>; see register.hpp. They only touch beams with a return unless stated otherwise;
// a beam that loses its return is made to look like an ideal no-return beam (invalidate_beam()).

#include <array>
#include <optional>
#include <vector>

#include "vtb/errors/error_model.hpp"
#include "vtb/errors/scan_ops.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::errors {

/// error.range_noise: NoiseModel on every range with a return. White noise per beam with
/// σ = sigma_m + sigma_per_m·r; bias, Gauss–Markov drift and random walk shared by all beams of
/// the sensor and advanced once per scan; quantization; the result is clamped to >= 0.
class RangeNoise final : public ErrorModel<LaserScan> {
 public:
  explicit RangeNoise(const ComponentContext& ctx);
  void start(TimeNs now) override;
  std::optional<LaserScan> process(const Sample<LaserScan>& in) override;

 private:
  NoiseParams noise_ = declare_noise("", "_m", "m", kAllButDensity | kSigmaPerUnit, "the range");
  NoiseModel model_;
  RandomStream noise_rng_;
};

/// error.range_limits: minimum and maximum range and maximum incidence angle. Out-of-range
/// returns are invalidated (mode "invalidate") or clamped to the limit (mode "clamp"); returns
/// beyond the incidence limit are always invalidated. The scan's range_min_m/range_max_m are
/// narrowed to the limits.
class RangeLimits final : public ErrorModel<LaserScan> {
 public:
  explicit RangeLimits(const ComponentContext& ctx);
  void configure() override;
  std::optional<LaserScan> process(const Sample<LaserScan>& in) override;

 private:
  Param<double>& min_range_ = param<double>("min_range_m", 0.0).unit("m").range(0.0, 1e6)
                                  .doc("returns nearer than this are invalid (or clamped)");
  Param<double>& max_range_ = param<double>("max_range_m", 1000.0).unit("m").range(0.0, 1e6)
                                  .doc("returns farther than this are invalid (or clamped)");
  Param<double>& max_incidence_ = param<double>("max_incidence_rad", 1.5707963267948966).unit("rad")
                                      .range(0.0, 1.5707963267948966)
                                      .doc("returns at a larger incidence angle (grazing) are invalid");
  Param<std::string>& mode_ = param("mode", "invalidate").one_of({"invalidate", "clamp"})
                                  .doc("what happens to a return outside [min_range_m, max_range_m]");
};

/// error.beam_dropout: random loss of single beams (probability per beam) and bursts in which
/// whole scans are lost (an EpisodeProcess: bursts start at burst_rate_hz, last
/// burst_mean_duration_s on average; a fraction λD/(1+λD) of the scans is lost). During a burst
/// the scan is not published (burst_mode "drop") or published without any return ("empty").
class BeamDropout final : public ErrorModel<LaserScan> {
 public:
  explicit BeamDropout(const ComponentContext& ctx);
  void configure() override;
  void start(TimeNs now) override;
  std::optional<LaserScan> process(const Sample<LaserScan>& in) override;
  [[nodiscard]] nlohmann::json report() const override;

 private:
  Param<double>& probability_ = param<double>("probability", 0.0).range(0.0, 1.0)
                                    .doc("probability that a beam with a return loses it");
  Param<double>& burst_rate_ = param<double>("burst_rate_hz", 0.0).unit("1/s").range(0.0, 1e6)
                                   .doc("rate at which bursts of whole-scan loss start (0: no bursts)");
  Param<double>& burst_duration_ = param<double>("burst_mean_duration_s", 0.5).unit("s").range(1e-9, 1e6)
                                       .doc("mean duration of a burst (exponentially distributed)");
  Param<std::string>& burst_mode_ = param("burst_mode", "drop").one_of({"drop", "empty"})
                                        .doc("drop: lost scans are not published; empty: published with no return");
  EpisodeProcess bursts_;
  RandomStream beam_rng_;
  RandomStream burst_rng_;
  std::uint64_t scans_ = 0;
  std::uint64_t scans_lost_ = 0;
  std::uint64_t beams_lost_ = 0;
};

/// error.window_dirt: dirt on the sensor window, a persistent occlusion mask in azimuth and
/// elevation. blotch_count round blotches are drawn once at start (centres uniform over the
/// scan's field of view, radii uniform in [0.5, 1.5]·blotch_radius_rad); their radii grow by
/// growth_rad_per_s and new blotches appear at new_blotch_rate_hz. Fixed sectors (sectors_rad,
/// pairs of azimuths [from, to], counter-clockwise) are always blocked. A blocked beam returns
/// nothing (blocked_return "none") or a return from the window itself at window_range_m.
class WindowDirt final : public ErrorModel<LaserScan> {
 public:
  explicit WindowDirt(const ComponentContext& ctx);
  void configure() override;
  void start(TimeNs now) override;
  std::optional<LaserScan> process(const Sample<LaserScan>& in) override;
  [[nodiscard]] nlohmann::json report() const override;
  /// Fraction of the beams blocked in the last scan.
  [[nodiscard]] double blocked_fraction() const { return blocked_fraction_; }

 private:
  struct Blotch {
    double u = 0.0;  ///< centre, normalized azimuth in [0, 1) of the field of view
    double v = 0.0;  ///< centre, normalized elevation in [0, 1)
    double radius_rad = 0.0;
    TimeNs born = 0;
  };
  Blotch draw_blotch(TimeNs born);

  Param<std::int64_t>& count_ = param("blotch_count", 0).range(0, 10000).doc("blotches on the window at the start");
  Param<double>& radius_ = param<double>("blotch_radius_rad", 0.05).unit("rad").range(0.0, 3.2)
                               .doc("mean initial blotch radius (angular, in azimuth-elevation)");
  Param<double>& growth_ = param<double>("growth_rad_per_s", 0.0).unit("rad/s").range(0.0, 10.0)
                               .doc("growth of every blotch radius over time");
  Param<double>& new_rate_ = param<double>("new_blotch_rate_hz", 0.0).unit("1/s").range(0.0, 1e3)
                                 .doc("rate at which new blotches appear");
  Param<std::vector<double>>& sectors_ = param<std::vector<double>>("sectors_rad", {}).unit("rad")
                                             .range(-6.3, 6.3)
                                             .doc("always blocked azimuth sectors: pairs from, to (counter-clockwise)");
  Param<std::string>& blocked_return_ = param("blocked_return", "none").one_of({"none", "window"})
                                            .doc("none: blocked beams return nothing; window: a return at window_range_m");
  Param<double>& window_range_ = param<double>("window_range_m", 0.05).unit("m").range(0.0, 10.0)
                                     .doc("range of the return from the dirt on the window (blocked_return: window)");
  std::vector<Blotch> blotches_;
  RandomStream dirt_rng_;
  TimeNs next_new_ = kTimeMax;
  bool born_set_ = false;
  double blocked_fraction_ = 0.0;
};

/// error.reflectivity: return probability and range noise from each beam's reflectivity ρ and
/// incidence θ: with s = ρ·cos θ, p_return = clamp((s − rho_min)/(rho_full − rho_min), 0, 1) and
/// σ = sigma0_m / max(s, epsilon)^gamma. Dark rocks and grazing angles return less and noisier.
class ReflectivityErrors final : public ErrorModel<LaserScan> {
 public:
  explicit ReflectivityErrors(const ComponentContext& ctx);
  void configure() override;
  std::optional<LaserScan> process(const Sample<LaserScan>& in) override;
  /// The model's return probability and σ for one beam.
  [[nodiscard]] double return_probability(double reflectivity, double incidence_rad) const;
  [[nodiscard]] double sigma_m(double reflectivity, double incidence_rad) const;

 private:
  Param<double>& rho_min_ = param<double>("rho_min", 0.02).range(0.0, 1.0)
                                .doc("effective reflectivity ρ·cosθ at and below which nothing returns");
  Param<double>& rho_full_ = param<double>("rho_full", 0.2).range(0.0, 1.0)
                                 .doc("effective reflectivity ρ·cosθ at and above which every beam returns");
  Param<double>& sigma0_ = param<double>("sigma0_m", 0.0).unit("m").at_least(0.0)
                               .doc("range noise σ at effective reflectivity 1");
  Param<double>& gamma_ = param<double>("gamma", 0.5).range(0.0, 10.0).doc("exponent of the σ growth for dark surfaces");
  Param<double>& epsilon_ = param<double>("epsilon", 0.01).range(1e-6, 1.0)
                                .doc("lower bound of ρ·cosθ in the σ formula (caps σ)");
  RandomStream beam_rng_;
};

/// error.class_noise: range noise σ and dropout probability chosen by the hit class of each
/// beam (context-dependent errors: tree bark, ground, rock, clutter, other).
class ClassNoise final : public ErrorModel<LaserScan> {
 public:
  explicit ClassNoise(const ComponentContext& ctx);
  std::optional<LaserScan> process(const Sample<LaserScan>& in) override;

 private:
  struct ClassParams {
    Param<double>* sigma = nullptr;
    Param<double>* dropout = nullptr;
  };
  ClassParams declare_class(const char* cls);
  std::array<ClassParams, 6> per_class_{};  // indexed by HitClass (kNone unused)
  RandomStream beam_rng_;
};

/// error.median_filter: median of the ranges over `window` neighbouring beams of a row.
class MedianFilter final : public ErrorModel<LaserScan> {
 public:
  explicit MedianFilter(const ComponentContext& ctx);
  void configure() override;
  std::optional<LaserScan> process(const Sample<LaserScan>& in) override;

 private:
  Param<std::int64_t>& window_ = param("window", 3).range(1, 1001)
                                     .doc("odd number of neighbouring beams (in a row) the median is taken over");
};

/// error.moving_average: mean of the ranges over `window` neighbouring beams of a row.
class MovingAverage final : public ErrorModel<LaserScan> {
 public:
  explicit MovingAverage(const ComponentContext& ctx);
  void configure() override;
  std::optional<LaserScan> process(const Sample<LaserScan>& in) override;

 private:
  Param<std::int64_t>& window_ = param("window", 3).range(1, 1001)
                                     .doc("odd number of neighbouring beams (in a row) the mean is taken over");
};

/// error.mixed_pixels: at a depth discontinuity (neighbouring returns in a row differ by more
/// than jump_threshold_m), with `probability` one of the two beams (either, equally likely)
/// returns a range uniformly between foreground and background; its hit class becomes "other"
/// and its object id 0 (it hit nothing real). Jumps are found on the input ranges.
class MixedPixels final : public ErrorModel<LaserScan> {
 public:
  explicit MixedPixels(const ComponentContext& ctx);
  std::optional<LaserScan> process(const Sample<LaserScan>& in) override;

 private:
  Param<double>& probability_ = param<double>("probability", 0.5).range(0.0, 1.0)
                                    .doc("probability that a depth discontinuity produces a mixed pixel");
  Param<double>& threshold_ = param<double>("jump_threshold_m", 0.5).unit("m").range(0.0, 1e6)
                                  .doc("smallest range difference of neighbouring beams that counts as a discontinuity");
  RandomStream beam_rng_;
};

}  // namespace vtb::errors
