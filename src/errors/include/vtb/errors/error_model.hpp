#pragma once
// The shape every error model shares: a trigger input `in`, an output `out`, a bypass between
// them (a disabled model forwards its input samples bit-identically, the board does that), and
// process(): one input sample in, a new payload (or nothing: the sample is lost) out. The input
// payload is never modified; the output keeps the input's stamp and frame.
//
// process() is public so that tests can drive a model without a board.

#include <optional>
#include <string>

#include "vtb/board/component.hpp"
#include "vtb/errors/noise_model.hpp"

namespace vtb::errors {

/// Which NoiseModel terms a component exposes as parameters (see declare_noise()).
enum NoiseTerms : unsigned {
  kSigma = 1U << 0U,
  kSigmaPerUnit = 1U << 1U,
  kDensity = 1U << 2U,
  kBias = 1U << 3U,
  kDrift = 1U << 4U,
  kWalk = 1U << 5U,
  kResolution = 1U << 6U,
  kAllButDensity = kSigma | kBias | kDrift | kWalk | kResolution,
};

/// The parameters of one NoiseModel declared on a component; unused terms stay null (= 0).
struct NoiseParams {
  Param<double>* sigma = nullptr;
  Param<double>* sigma_per_unit = nullptr;
  Param<double>* noise_density = nullptr;
  Param<double>* bias = nullptr;
  Param<double>* drift_sigma = nullptr;
  Param<double>* drift_tau_s = nullptr;
  Param<double>* random_walk = nullptr;
  Param<double>* resolution = nullptr;
  [[nodiscard]] NoiseOptions options() const;
};

template <Payload T>
class ErrorModel : public Component {
 public:
  explicit ErrorModel(const ComponentContext& ctx) : Component(ctx) { bypass(in_, out_); }

  void react(TimeNs /*now*/) override {
    in_.consume([&](const Sample<T>& s) {
      if (std::optional<T> value = process(s)) out_.publish(make_sample(s.stamp, s.frame, std::move(*value)));
    });
  }

  /// The error applied to one sample: the new payload, or nullopt when the sample is lost.
  virtual std::optional<T> process(const Sample<T>& in) = 0;

 protected:
  /// Seconds since the previous processed sample's stamp (0 for the first one).
  double interval_s(TimeNs stamp) {
    const double dt = has_last_ ? ns_to_seconds(stamp - last_stamp_) : 0.0;
    has_last_ = true;
    last_stamp_ = stamp;
    return dt > 0.0 ? dt : 0.0;
  }
  [[nodiscard]] bool first_sample() const { return !has_last_; }

  /// Declares the parameters of a NoiseModel named `<prefix><term><suffix>` in `unit`:
  /// sigma, sigma_per<suffix> (growth with the value; "sigma_per_unit" without suffix),
  /// noise_density<suffix>_per_sqrt_hz, bias,
  /// drift_sigma, drift_tau_s, random_walk<suffix>_per_sqrt_s, resolution (each <prefix>...<suffix>).
  NoiseParams declare_noise(const std::string& prefix, const std::string& suffix, const std::string& unit,
                            unsigned terms, const std::string& what) {
    NoiseParams p;
    if ((terms & kSigma) != 0U) {
      p.sigma = &this->template param<double>(prefix + "sigma" + suffix, 0.0)
                     .unit(unit).at_least(0.0).doc("standard deviation of the white noise on " + what);
    }
    if ((terms & kSigmaPerUnit) != 0U) {
      p.sigma_per_unit = &this->template param<double>(prefix + (suffix.empty() ? std::string("sigma_per_unit") : "sigma_per" + suffix), 0.0)
                              .unit(unit + "/" + unit).range(0.0, 1.0)
                              .doc("growth of the noise σ with the value: σ = sigma + k·|" + what + "|");
    }
    if ((terms & kDensity) != 0U) {
      p.noise_density = &this->template param<double>(prefix + "noise_density" + suffix + "_per_sqrt_hz", 0.0)
                             .unit(unit + "/√Hz").at_least(0.0)
                             .doc("white noise density on " + what + " (σ per sample = density/√Δt)");
    }
    if ((terms & kBias) != 0U) {
      p.bias = &this->template param<double>(prefix + "bias" + suffix, 0.0).unit(unit).doc("constant offset added to " + what);
    }
    if ((terms & kDrift) != 0U) {
      p.drift_sigma = &this->template param<double>(prefix + "drift_sigma" + suffix, 0.0)
                           .unit(unit).at_least(0.0)
                           .doc("stationary σ of the first-order Gauss–Markov drift of " + what);
      p.drift_tau_s = &this->template param<double>(prefix + "drift_tau_s", 100.0)
                           .unit("s").range(1e-6, 1e9).doc("correlation time of the drift of " + what);
    }
    if ((terms & kWalk) != 0U) {
      p.random_walk = &this->template param<double>(prefix + "random_walk" + suffix + "_per_sqrt_s", 0.0)
                           .unit(unit + "/√s").at_least(0.0)
                           .doc("random walk intensity on " + what + " (step σ = value·√Δt)");
    }
    if ((terms & kResolution) != 0U) {
      p.resolution = &this->template param<double>(prefix + "resolution" + suffix, 0.0)
                          .unit(unit).at_least(0.0).doc("quantization step of " + what + " (0: none)");
    }
    return p;
  }

  Input<T>& in_ = this->template input<T>("in", InputKind::kTrigger, "samples without this error (ideal or upstream)");
  Output<T>& out_ = this->template output<T>("out", "the same samples with this error applied (new payloads)");

 private:
  bool has_last_ = false;
  TimeNs last_stamp_ = 0;
};

}  // namespace vtb::errors
