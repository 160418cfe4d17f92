#pragma once
// Resampling as a pure function of the weights (after MRPT's computeResampling): the scheme is
// named in an enum, the random numbers come from the caller's stream, the result is the list of
// parent indices (ascending), one per new particle.

#include <cstddef>
#include <span>
#include <string_view>
#include <vector>

#include "vtb/core/random.hpp"

namespace vtb::localization {

enum class ResamplingScheme {
  systematic,   ///< one uniform offset, N evenly spaced pointers (lowest variance, the default)
  stratified,   ///< one uniform per stratum [i/N, (i+1)/N)
  residual,     ///< floor(N w_i) deterministic copies, the rest multinomial on the residuals
  multinomial,  ///< N independent draws from the categorical distribution
};

/// "systematic", "stratified", "residual", "multinomial"; InputError (with the valid names)
/// otherwise.
[[nodiscard]] ResamplingScheme parse_resampling_scheme(std::string_view name);
[[nodiscard]] std::string_view to_string(ResamplingScheme scheme);

/// Draws `count` parent indices from the (unnormalized, non-negative, finite, not all zero)
/// weights. Returned indices are ascending. Throws InputError for invalid weights (empty weights
/// with count > 0, negative / non-finite entries, zero sum).
[[nodiscard]] std::vector<std::size_t> resample(std::span<const double> weights, std::size_t count,
                                                ResamplingScheme scheme, RandomStream& rng);
/// Same number of particles as weights.
[[nodiscard]] std::vector<std::size_t> resample(std::span<const double> weights, ResamplingScheme scheme,
                                                RandomStream& rng);

/// Effective sample size 1 / sum(w_i^2) of the normalized weights (0 for an empty or all-zero set).
[[nodiscard]] double effective_sample_size(std::span<const double> weights);
/// Effective sample size from log-weights (stable: shifts by the maximum). Entries of -inf
/// count as zero weight; NaN entries throw InputError.
[[nodiscard]] double effective_sample_size_from_log(std::span<const double> log_weights);

/// log(sum(exp(x_i))), stable; -inf for an empty set or all -inf.
[[nodiscard]] double log_sum_exp(std::span<const double> values);

}  // namespace vtb::localization
