#pragma once
// Range-noise parameters of a real laser scanner from repeated scans of a static scene.
//
//   vtb::record::RecordingReader reader("intel.mcap", registry);
//   const vtb::errors::NoiseFit fit = vtb::errors::fit_range_noise(reader, {});
//   std::cout << fit.report();
//
// Method:
//  1. Still stretches: maximal runs of odometry samples with |v| and |ω| below thresholds and the
//     pose within a small distance/angle of the run's first pose, lasting at least min_still_s.
//     Scans stamped inside a stretch (minus a margin at both ends, for timestamp jitter between
//     laser and odometry) are repeated views of one static scene.
//  2. Per stretch and beam: the readings with a return give a median and a mean; the residuals
//     (reading - the beam's median) of all beams are pooled. A beam needs `min_returns` returns.
//  3. σ three ways: σ_MAD = 1.4826·median|residual| (robust; with quantized readings — the CARMEN
//     logs have 1 cm steps and most residuals are exactly 0 — the median is taken from the grouped
//     distribution, each value spread over its quantization bin); σ = the pooled sample standard
//     deviation about each beam's mean (n-1 per beam; dominated by people walking by and by mixed
//     pixels at depth edges); σ_trimmed = the RMS residual after dropping residuals beyond
//     max(k·σ_MAD, 3 quantization steps). σ_MAD and σ_trimmed have Sheppard's correction q²/12
//     removed, i.e. they estimate the noise before quantization. σ per range bin (by the beam's
//     median range) the same ways.
//  4. Dropouts: among beams that return in at least half the scans of a stretch, the fraction of
//     their readings without a return; spurious returns: the converse for beams that mostly do not
//     return; flipping beams: the fraction of beams that change between return and no return at
//     least once within a stretch.
//  5. Bias relative to the true range is NOT identifiable from static scans alone (no ground
//     truth distance). What is reported instead is the skew mean - median of the beams, which a
//     symmetric noise model would have at 0; it is not a calibration bias.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "vtb/core/time.hpp"
#include "vtb/record/recording.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::errors {

struct FitNoiseOptions {
  std::string scan_topic = "laser.scan";          ///< vtb.LaserScan topic
  std::string odometry_topic = "odometry.odom";   ///< vtb.Odometry topic
  double min_still_s = 2.0;                       ///< shortest still stretch used [s]
  double max_speed_mps = 0.005;                   ///< |v| at or below this counts as still [m/s]
  double max_yaw_rate_radps = 0.005;              ///< |ω| at or below this counts as still [rad/s]
  double max_pose_change_m = 0.002;               ///< pose drift allowed within a stretch [m]
  double max_heading_change_rad = 0.002;          ///< heading drift allowed within a stretch [rad]
  double edge_margin_s = 0.5;                     ///< scans this close to a stretch's ends are not used [s]
  std::size_t min_scans = 5;                      ///< a stretch needs this many scans
  std::size_t min_returns = 3;                    ///< a beam needs this many returns in a stretch
  double trim_k = 4.0;                            ///< σ_trimmed drops |residual| > max(trim_k·σ_MAD, 3 steps)
  /// Upper edges of the range bins [m] (the first bin starts at 0).
  std::vector<double> range_bin_edges_m{1.0, 2.0, 3.0, 5.0, 8.0, 12.0, 20.0, 40.0, 80.0};

  /// Throws InputError naming the field.
  void validate() const;
};

/// A span of odometry during which the robot stood still.
struct StillStretch {
  TimeNs start = 0;
  TimeNs end = 0;
  std::size_t odometry_samples = 0;
  std::size_t scans = 0;  ///< scans used from it (filled by the fit)
  [[nodiscard]] double duration_s() const { return ns_to_seconds(end - start); }
};

/// Noise statistics of one group of residuals.
struct NoiseStatistics {
  std::uint64_t residuals = 0;  ///< readings with a return that entered the statistics
  std::uint64_t beams = 0;      ///< beam series (beam × stretch) contributing
  /// 1.4826·median|residual|, from the grouped distribution when readings are quantized, with
  /// Sheppard's correction (variance - q²/12) for the quantization step q.
  double sigma_mad_m = 0.0;
  double sigma_m = 0.0;          ///< plain pooled σ about each beam's mean (outliers included)
  double sigma_trimmed_m = 0.0;  ///< RMS residual after trimming, Sheppard-corrected
  double sigma_mad_uncorrected_m = 0.0;      ///< σ_MAD before Sheppard's correction
  double sigma_trimmed_uncorrected_m = 0.0;  ///< σ_trimmed before Sheppard's correction
  double trimmed_fraction = 0.0;  ///< share of residuals σ_trimmed dropped
  double mean_minus_median_m = 0.0;
};

struct RangeBinNoise {
  double range_min_m = 0.0;
  double range_max_m = 0.0;
  NoiseStatistics stats;
};

struct NoiseFit {
  std::vector<StillStretch> stretches;  ///< still stretches found (scans > 0: used)
  std::size_t stretches_used = 0;
  std::size_t scans_total = 0;          ///< scans in the recording
  std::size_t scans_used = 0;
  std::size_t odometry_samples = 0;
  double still_time_s = 0.0;            ///< total duration of the stretches used
  double resolution_m = 0.0;            ///< smallest step between distinct readings of a beam (quantization)
  NoiseStatistics overall;
  std::vector<RangeBinNoise> bins;
  double dropout_rate = 0.0;            ///< missing readings of mostly-returning beams
  double spurious_return_rate = 0.0;    ///< returns of mostly-empty beams
  double flipping_beam_fraction = 0.0;  ///< beams that switch between return and none within a stretch
  std::uint64_t readings = 0;           ///< beam readings in the stretches used

  [[nodiscard]] nlohmann::json to_json() const;
  [[nodiscard]] std::string report() const;
};

/// Still stretches of an odometry series (sorted by time).
[[nodiscard]] std::vector<StillStretch> find_still_stretches(const std::vector<std::pair<TimeNs, Odometry>>& odometry,
                                                             const FitNoiseOptions& options);

/// Ranges of the scans of one stretch: [scan][beam], +inf = no return. All scans of one stretch
/// must have the same beam count (others are dropped by the caller).
using StaticScans = std::vector<std::vector<float>>;

/// The statistics of step 2..5 over the scans of the used stretches.
[[nodiscard]] NoiseFit fit_static_scans(const std::vector<StaticScans>& stretches, const FitNoiseOptions& options);

/// The whole method on a recording. Throws InputError for missing topics or no usable stretch.
[[nodiscard]] NoiseFit fit_range_noise(record::RecordingReader& reader, const FitNoiseOptions& options);

}  // namespace vtb::errors
