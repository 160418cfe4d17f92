#pragma once
// KidnapMonitor: detects a kidnapped robot (augmented-MCL style) from the quality of each
// update, the per-observation log-likelihood ratio of the local map against "all clutter":
//
//   fast += quality_fast_rate * (quality - fast)     short-term average
//   slow += quality_slow_rate * (quality - slow)     long-term average
//   low   = fast < min_quality  or  fast < slow - drop
//
// (both start at the first quality after a reset). While tracking, `patience` low updates in a
// row mean "kidnapped"; the filter then re-initializes. Non-finite qualities are ignored.

#include <cstddef>

namespace vtb::localization {

struct KidnapOptions {
  bool detection = true;            ///< detect a kidnapped robot at all
  double quality_fast_rate = 0.2;   ///< EMA rate of the short-term average, in (0, 1]
  double quality_slow_rate = 0.02;  ///< EMA rate of the long-term average, in (0, quality_fast_rate]
  double min_quality = 0.3;         ///< short-term average below this is low, finite
  double drop = 3.0;                ///< short-term this far below the long-term is low, >= 0
  std::size_t patience = 15;        ///< low updates in a row that mean "kidnapped", > 0
  /// The filter's response when no area of interest is known: a new global search around the
  /// last estimate with this position sigma (heading unknown) [m], > 0. (With an area, the
  /// search covers the area.) Kept here, not with the filter, because it is used only as the
  /// reaction to a kidnap and is configured together with the detection.
  double reinit_sigma_xy_m = 5.0;

  /// Throws InputError naming the first bad field ("kidnap.<field>").
  void validate() const;
};

class KidnapMonitor {
 public:
  /// Throws InputError for invalid options.
  explicit KidnapMonitor(KidnapOptions options = {});

  /// A new belief (initialization, or the switch to tracking): the averages restart at the next
  /// quality and the run of low updates is cleared. The averages keep their values until then.
  void reset();

  /// Feeds the quality of one update; `tracking` = the filter is tracking (only then can it be
  /// kidnapped, but the averages are kept in every mode). True = kidnapped.
  [[nodiscard]] bool observe(double quality, bool tracking);

  [[nodiscard]] double quality_fast() const { return fast_; }
  [[nodiscard]] double quality_slow() const { return slow_; }
  /// Low updates in a row while tracking.
  [[nodiscard]] std::size_t low_run() const { return low_run_; }
  [[nodiscard]] const KidnapOptions& options() const { return options_; }

 private:
  KidnapOptions options_;
  bool started_ = false;
  double fast_ = 0.0, slow_ = 0.0;
  std::size_t low_run_ = 0;
};

}  // namespace vtb::localization
