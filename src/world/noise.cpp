#include "vtb/world/noise.hpp"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <array>
#include <cmath>

#include "vtb/core/error.hpp"

namespace vtb::world {

namespace {

std::uint64_t mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

std::uint64_t lattice_hash(std::int64_t ix, std::int64_t iy, std::uint64_t seed) {
  const auto ux = static_cast<std::uint64_t>(ix);
  const auto uy = static_cast<std::uint64_t>(iy);
  return mix(seed ^ mix(ux * 0x9E3779B97F4A7C15ULL + 0x632BE59BD9B4E019ULL) ^ (uy * 0xC2B2AE3D27D4EB4FULL));
}

// 16 unit gradients evenly spread over the circle.
const std::array<std::array<double, 2>, 16>& gradients() {
  static const std::array<std::array<double, 2>, 16> table = [] {
    std::array<std::array<double, 2>, 16> t{};
    for (std::size_t k = 0; k < t.size(); ++k) {
      const double a = 2.0 * 3.14159265358979323846 * (static_cast<double>(k) + 0.5) / 16.0;
      t[k] = {std::cos(a), std::sin(a)};
    }
    return t;
  }();
  return table;
}

double fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

double corner(std::int64_t ix, std::int64_t iy, double fx, double fy, std::uint64_t seed) {
  const auto& g = gradients()[lattice_hash(ix, iy, seed) & 15U];
  return g[0] * fx + g[1] * fy;
}

// Perlin-style gradient noise, roughly in [-0.7, 0.7].
double gradient_noise(double x, double y, std::uint64_t seed) {
  const double flx = std::floor(x);
  const double fly = std::floor(y);
  const auto ix = static_cast<std::int64_t>(flx);
  const auto iy = static_cast<std::int64_t>(fly);
  const double fx = x - flx;
  const double fy = y - fly;
  const double n00 = corner(ix, iy, fx, fy, seed);
  const double n10 = corner(ix + 1, iy, fx - 1.0, fy, seed);
  const double n01 = corner(ix, iy + 1, fx, fy - 1.0, seed);
  const double n11 = corner(ix + 1, iy + 1, fx - 1.0, fy - 1.0, seed);
  const double u = fade(fx);
  const double v = fade(fy);
  return (1.0 - v) * ((1.0 - u) * n00 + u * n10) + v * ((1.0 - u) * n01 + u * n11);
}

}  // namespace

void FractalReliefOptions::validate(const char* prefix) const {
  if (!(amplitude_m >= 0.0) || !std::isfinite(amplitude_m)) {
    throw InputError(fmt::format("{}.amplitude_m = {} must be >= 0", prefix, amplitude_m));
  }
  if (!(wavelength_m > 0.0)) throw InputError(fmt::format("{}.wavelength_m = {} must be > 0", prefix, wavelength_m));
  if (octaves < 1 || octaves > 16) throw InputError(fmt::format("{}.octaves = {} must be in [1, 16]", prefix, octaves));
  if (!(hurst > 0.0 && hurst <= 1.5)) throw InputError(fmt::format("{}.hurst = {} must be in (0, 1.5]", prefix, hurst));
}

double fractal_height(const FractalReliefOptions& config, std::uint64_t seed, double x, double y) {
  if (config.amplitude_m == 0.0) return 0.0;
  double sum = 0.0;
  double frequency = 1.0 / config.wavelength_m;
  double amplitude = config.amplitude_m * 1.4;  // noise is roughly ±0.7
  const double gain = std::pow(2.0, -config.hurst);
  for (int o = 0; o < config.octaves; ++o) {
    const std::uint64_t octave_seed = mix(seed + static_cast<std::uint64_t>(o) * 0x9E3779B97F4A7C15ULL);
    // A per-octave offset keeps the lattice points of successive octaves from lining up at the origin.
    const double off_x = static_cast<double>(octave_seed >> 40) * 0x1.0p-24 * 1000.0;
    const double off_y = static_cast<double>((octave_seed >> 16) & 0xFFFFFFULL) * 0x1.0p-24 * 1000.0;
    sum += amplitude * gradient_noise(x * frequency + off_x, y * frequency + off_y, octave_seed);
    frequency *= 2.0;
    amplitude *= gain;
  }
  return sum;
}

void add_fractal_relief(const FractalReliefOptions& config, std::uint64_t seed, Heightfield& heightfield) {
  if (config.amplitude_m == 0.0) return;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, heightfield.ny(), 16), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t j = r.begin(); j != r.end(); ++j) {
      const double y = heightfield.node_y(j);
      for (std::size_t i = 0; i < heightfield.nx(); ++i) {
        heightfield.node(i, j) += static_cast<float>(fractal_height(config, seed, heightfield.node_x(i), y));
      }
    }
  });
}

}  // namespace vtb::world
