#include "vtb/errors/error_model.hpp"

namespace vtb::errors {

NoiseOptions NoiseParams::options() const {
  auto value = [](const Param<double>* p, double fallback) { return p != nullptr ? p->value() : fallback; };
  NoiseOptions o;
  o.sigma = value(sigma, 0.0);
  o.sigma_per_unit = value(sigma_per_unit, 0.0);
  o.noise_density = value(noise_density, 0.0);
  o.bias = value(bias, 0.0);
  o.drift_sigma = value(drift_sigma, 0.0);
  o.drift_tau_s = value(drift_tau_s, o.drift_tau_s);
  o.random_walk = value(random_walk, 0.0);
  o.resolution = value(resolution, 0.0);
  return o;
}

}  // namespace vtb::errors
