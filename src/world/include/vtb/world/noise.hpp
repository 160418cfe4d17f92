#pragma once
// Multi-scale fractal relief: summed octaves of 2D gradient noise. The lattice gradients come from a
// hash of (cell, octave, seed), so a relief is a pure function of its seed and parameters: the
// same everywhere, whatever the thread count.

#include <cstdint>

#include "vtb/world/heightfield.hpp"

namespace vtb::world {

struct FractalReliefOptions {
  double amplitude_m = 1.5;     // height amplitude of the largest octave (m); 0 disables the relief
  double wavelength_m = 64.0;   // wavelength of the largest octave (m)
  int octaves = 7;              // number of octaves (each halves the wavelength)
  double hurst = 0.8;           // roughness: octave o has amplitude amplitude_m * 2^(-hurst*o), in (0, 1.5]

  /// Throws vtb::InputError for negative amplitude, non-positive wavelength, octaves outside
  /// [1, 16] or hurst outside (0, 1.5]; `prefix` names the config block in messages.
  void validate(const char* prefix) const;
};

/// Fractal height at (x, y) for the given seed.
[[nodiscard]] double fractal_height(const FractalReliefOptions& config, std::uint64_t seed, double x, double y);

/// Adds the relief to every node of `heightfield` (parallel, deterministic).
void add_fractal_relief(const FractalReliefOptions& config, std::uint64_t seed, Heightfield& heightfield);

}  // namespace vtb::world
