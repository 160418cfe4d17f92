#pragma once
// What a run did, as time series for the report: taps on the board's outputs collect the ground
// truth, every position fix (the Visual GPS estimate and real/simulated GPS), odometry dead
// reckoning, landmark detections and numeric filter statistics while the scheduler runs.
//
// Which outputs are collected is decided by payload type, not by component names:
//   truth       the first vtb.Pose3DWithCovariance output with the ground-truth role (rover.truth,
//               or a replayed recording's truth topic, e.g. truth.pose);
//   fixes       every vtb.GpsFix output;
//   odometry    every vtb.Odometry output (its integrated pose, odometry frame);
//   detections  every vtb.LandmarkObservations output (base_link);
//   statistics  every output of a type named vtb.FilterStatistics: its numeric JSON fields.
// Series are thinned to at most one sample per `min_interval_s` (detections: one local map per
// `detection_interval_s`, up to `max_detections` landmarks per output).
//
// The trace is streamed to disk while the run goes, so memory stays flat over a mission-length
// run and a killed run leaves what it had: trace.tsv (every collected sample, one per line, see
// run_trace.cpp) and metrics.csv (the error rows of report.hpp, written as soon as the truth
// covers an estimate). Both are written under temporary names (NAME.partial-PID) and renamed into
// place by finish(). The report reads trace.tsv back with read_trace(), thinned to a size a page
// can draw.

#include <cstddef>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "vtb/core/time.hpp"
#include "vtb/experiment/metrics.hpp"

namespace vtb {
class Board;
}

namespace vtb::experiment {

/// An odometry pose (odometry frame) at a time.
struct TracePose {
  double t_s = 0.0;
  double x = 0.0, y = 0.0, heading = 0.0;
};

struct TraceFix {
  double t_s = 0.0;
  double x = 0.0, y = 0.0;
  bool has_heading = false;
  double heading = 0.0;
  double cov_xx = 0.0, cov_xy = 0.0, cov_yy = 0.0;
  int status = 0;  ///< GpsFix::Status as a number (0 no fix, 1 fix, 2 differential, 3 estimate)
};

struct TraceDetection {
  double t_s = 0.0;
  double x_robot = 0.0, y_robot = 0.0;
  double diameter = 0.0;
  std::string landmark_class;
};

/// A picture of a stereo detector's work at one instant: the left image with the detections drawn
/// beside the colour-mapped disparity, a JPEG file in the run's directory.
struct TraceSnapshot {
  std::string component;  ///< the detector's name
  double t_s = 0.0;
  std::string file;       ///< its name in the run's directory
};

template <class T>
struct TraceSeries {
  std::string topic;           ///< "component.port"
  std::string component_type;  ///< e.g. "localization.visual_gps"
  std::vector<T> samples;
};

struct TraceScalars {
  std::string topic;
  std::map<std::string, std::vector<std::pair<double, double>>> fields;  ///< name -> (t_s, value)
};

struct RunTrace {
  double start_s = 0.0;  ///< sim time of the run start
  std::string truth_topic;
  std::vector<TruthPose2> truth;
  std::vector<TraceSeries<TraceFix>> fixes;
  std::vector<TraceSeries<TracePose>> odometry;
  std::vector<TraceSeries<TraceDetection>> detections;
  std::vector<TraceScalars> statistics;
  std::vector<TraceSnapshot> snapshots;
};

struct TraceOptions {
  double min_interval_s = 0.1;         ///< thinning of truth, fixes, odometry, statistics [s], >= 0
  double detection_interval_s = 1.0;   ///< thinning of detections (whole local maps) [s], >= 0
  std::size_t max_detections = 20000;  ///< landmarks kept per detection output (the first ones)
  /// Snapshots of each stereo detector (perception::StereoLandmarkDetector): at most this many,
  /// the first at its first image, then every snapshot_interval_s.
  std::size_t max_snapshots = 4;
  double snapshot_interval_s = 60.0;
};

/// Attaches taps to `board`'s outputs; while the board runs, the trace goes to
/// `out_dir`/trace.tsv and the error rows to `out_dir`/metrics.csv (both under temporary names
/// until finish()). The collector must outlive the run (the taps hold a pointer to its state).
class TraceCollector {
 public:
  static constexpr const char* kTraceFile = "trace.tsv";
  static constexpr const char* kMetricsFile = "metrics.csv";

  TraceCollector(Board& board, TimeNs start_time, const std::filesystem::path& out_dir, TraceOptions options = {});
  TraceCollector(const TraceCollector&) = delete;
  TraceCollector& operator=(const TraceCollector&) = delete;
  /// Without finish(): abandon().
  ~TraceCollector();

  /// Writes the rows still waiting for truth (an estimate at the last truth time), flushes and
  /// renames both files into place. Throws RuntimeError on I/O failure.
  void finish();
  struct KeptFile {
    std::string what;  ///< "trace", "metrics table"
    std::filesystem::path file;
  };
  /// For a failed run: stops collecting, keeps the files that hold samples under their temporary
  /// names (returned) and removes the others.
  std::vector<KeptFile> abandon();

 private:
  struct State;
  std::shared_ptr<State> state_;
};

struct TraceReadOptions {
  std::size_t max_samples = 6000;      ///< per series (per field of a statistics output), evenly thinned
  std::size_t max_detections = 20000;  ///< landmarks per detection output (the first ones)
};

/// A trace file written by TraceCollector, thinned to `options`. Throws InputError (file:line)
/// for a file that is not one.
[[nodiscard]] RunTrace read_trace(const std::filesystem::path& file, const TraceReadOptions& options = {});

}  // namespace vtb::experiment
