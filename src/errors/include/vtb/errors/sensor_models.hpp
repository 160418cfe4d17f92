#pragma once
// Error models for scalar-ish sensors: a generic scalar, GPS, compass, wheel odometry, IMU.

#include <array>
#include <optional>

#include "vtb/board/types.hpp"
#include "vtb/errors/error_model.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::errors {

/// error.scalar_noise: the full NoiseModel on a vtb.Scalar (white noise, σ growing with |x|,
/// noise density, bias, Gauss–Markov drift, random walk, quantization).
class ScalarNoise final : public ErrorModel<Scalar> {
 public:
  explicit ScalarNoise(const ComponentContext& ctx);
  void start(TimeNs now) override;
  std::optional<Scalar> process(const Sample<Scalar>& in) override;

 private:
  NoiseParams noise_ = declare_noise("", "", "input unit", kAllButDensity | kSigmaPerUnit | kDensity, "the value");
  Param<double>& nominal_rate_ = param<double>("nominal_rate_hz", 100.0).unit("Hz").range(1e-6, 1e9)
                                     .doc("sample rate assumed for the noise density before two samples were seen");
  NoiseModel model_;
  RandomStream noise_rng_;
};

/// error.gps: white noise (horizontal, vertical) plus Gauss–Markov drift per axis, outages
/// (e.g. under forest canopy: they start at outage_rate_hz and last outage_mean_duration_s on
/// average; the fix is published with status no_fix and no position, or not at all) and
/// multipath episodes (start at multipath_rate_hz, last multipath_mean_duration_s; during one, a
/// constant horizontal offset of σ multipath_sigma_m per axis, drawn at its start, is added; the
/// reported covariance does not know). The reported covariance gets the white noise variances.
class GpsErrors final : public ErrorModel<GpsFix> {
 public:
  explicit GpsErrors(const ComponentContext& ctx);
  void start(TimeNs now) override;
  std::optional<GpsFix> process(const Sample<GpsFix>& in) override;
  [[nodiscard]] nlohmann::json report() const override;

 private:
  Param<double>& sigma_h_ = param<double>("sigma_horizontal_m", 0.0).unit("m").at_least(0.0)
                                .doc("white noise σ of x and y");
  Param<double>& sigma_v_ = param<double>("sigma_vertical_m", 0.0).unit("m").at_least(0.0).doc("white noise σ of z");
  Param<double>& drift_sigma_ = param<double>("drift_sigma_m", 0.0).unit("m").at_least(0.0)
                                    .doc("stationary σ of the Gauss–Markov drift of each axis");
  Param<double>& drift_tau_ = param<double>("drift_tau_s", 60.0).unit("s").range(1e-6, 1e9)
                                  .doc("correlation time of the drift");
  Param<double>& outage_rate_ = param<double>("outage_rate_hz", 0.0).unit("1/s").range(0.0, 1e3)
                                    .doc("rate at which outages start (0: none)");
  Param<double>& outage_duration_ = param<double>("outage_mean_duration_s", 10.0).unit("s").range(1e-9, 1e9)
                                        .doc("mean outage duration (exponentially distributed)");
  Param<std::string>& outage_mode_ = param("outage_mode", "no_fix").one_of({"no_fix", "drop"})
                                         .doc("no_fix: publish status no_fix without position; drop: publish nothing");
  Param<double>& multipath_rate_ = param<double>("multipath_rate_hz", 0.0).unit("1/s").range(0.0, 1e3)
                                       .doc("rate at which multipath episodes start (0: none)");
  Param<double>& multipath_duration_ = param<double>("multipath_mean_duration_s", 5.0).unit("s").range(1e-9, 1e9)
                                           .doc("mean multipath episode duration");
  Param<double>& multipath_sigma_ = param<double>("multipath_sigma_m", 20.0).unit("m").at_least(0.0)
                                        .doc("σ of the horizontal position jump per axis during multipath");

  std::array<NoiseModel, 3> axis_;
  EpisodeProcess outages_;
  EpisodeProcess multipath_;
  std::array<double, 2> jump_{};
  std::uint64_t jump_episode_ = 0;
  RandomStream noise_rng_, outage_rng_, multipath_rng_;
  std::uint64_t fixes_ = 0, outage_fixes_ = 0, multipath_fixes_ = 0;
};

/// error.compass: heading noise, constant bias, Gauss–Markov drift, bias steps (at step_rate_hz
/// the bias jumps by N(0, step_sigma_rad²); e.g. a magnetic disturbance), a sinusoidal
/// disturbance (amplitude, period, random phase) and quantization. The heading is wrapped to
/// (−π, π]; the reported variance gets sigma_rad².
class CompassErrors final : public ErrorModel<CompassHeading> {
 public:
  explicit CompassErrors(const ComponentContext& ctx);
  void start(TimeNs now) override;
  std::optional<CompassHeading> process(const Sample<CompassHeading>& in) override;

 private:
  NoiseParams noise_ = declare_noise("", "_rad", "rad", kSigma | kBias | kDrift | kResolution, "the heading");
  Param<double>& step_rate_ = param<double>("step_rate_hz", 0.0).unit("1/s").range(0.0, 1e3)
                                  .doc("rate of bias steps (Poisson)");
  Param<double>& step_sigma_ = param<double>("step_sigma_rad", 0.0).unit("rad").at_least(0.0)
                                   .doc("σ of one bias step");
  Param<double>& sine_amplitude_ = param<double>("sine_amplitude_rad", 0.0).unit("rad").at_least(0.0)
                                       .doc("amplitude of the sinusoidal disturbance");
  Param<double>& sine_period_ = param<double>("sine_period_s", 60.0).unit("s").range(1e-6, 1e9)
                                    .doc("period of the sinusoidal disturbance");
  NoiseModel model_;
  RandomStream noise_rng_, step_rng_;
  double step_bias_ = 0.0;
  double phase_ = 0.0;
  TimeNs next_step_ = kTimeMax;
  bool started_ = false;
};

/// error.odometry: scale error on the forward speed (v' = (1 + scale_error)·v + noise), a
/// heading-rate bias (ω' = ω + heading_rate_bias_radps + noise), and the dead-reckoned pose and
/// distance re-integrated from v', ω' (exact arcs, each sample's v', ω' held over the interval
/// since the previous sample; the first sample's pose and distance are taken as the start).
class OdometryErrors final : public ErrorModel<Odometry> {
 public:
  explicit OdometryErrors(const ComponentContext& ctx);
  void start(TimeNs now) override;
  std::optional<Odometry> process(const Sample<Odometry>& in) override;

 private:
  Param<double>& scale_error_ = param<double>("scale_error", 0.0).range(-0.9, 10.0)
                                    .doc("relative error of the forward speed (0.02: 2 % too far)");
  Param<double>& rate_bias_ = param<double>("heading_rate_bias_radps", 0.0).unit("rad/s")
                                  .doc("constant offset of the yaw rate");
  NoiseParams v_noise_ = declare_noise("v_", "_mps", "m/s", kSigma | kDrift, "the forward speed");
  NoiseParams w_noise_ = declare_noise("w_", "_radps", "rad/s", kSigma | kDrift, "the yaw rate");
  NoiseModel v_model_, w_model_;
  RandomStream v_rng_, w_rng_;
  Pose2 pose_;
  double distance_m_ = 0.0;
};

/// error.imu: per axis (x, y, z) gyro and accelerometer errors, each axis an independent
/// NoiseModel: white noise density, constant bias (per axis), bias instability as a Gauss–Markov
/// process (σ, τ), random walk, quantization.
class ImuErrors final : public ErrorModel<ImuSample> {
 public:
  explicit ImuErrors(const ComponentContext& ctx);
  void configure() override;
  void start(TimeNs now) override;
  std::optional<ImuSample> process(const Sample<ImuSample>& in) override;

 private:
  NoiseParams gyro_ = declare_noise("gyro_", "_radps", "rad/s", kDensity | kDrift | kWalk | kResolution,
                                    "each gyro axis");
  Param<std::vector<double>>& gyro_bias_ = param<std::vector<double>>("gyro_bias_radps", {0.0, 0.0, 0.0})
                                               .unit("rad/s").doc("constant gyro bias x, y, z");
  NoiseParams accel_ = declare_noise("accel_", "_mps2", "m/s²", kDensity | kDrift | kWalk | kResolution,
                                     "each accelerometer axis");
  Param<std::vector<double>>& accel_bias_ = param<std::vector<double>>("accel_bias_mps2", {0.0, 0.0, 0.0})
                                                .unit("m/s²").doc("constant accelerometer bias x, y, z");
  Param<double>& nominal_rate_ = param<double>("nominal_rate_hz", 100.0).unit("Hz").range(1e-6, 1e9)
                                     .doc("sample rate assumed for the noise density of the first sample");
  std::array<NoiseModel, 3> gyro_axis_, accel_axis_;
  std::array<RandomStream, 6> axis_rng_;
  double last_dt_s_ = 0.01;
};

}  // namespace vtb::errors
