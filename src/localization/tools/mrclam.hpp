#pragma once
// UTIAS MRCLAM dataset (Leung et al., IJRR 2011) reader and a filter evaluation on it.
// A development tool: the recording / replay path replaces it later.
//
// Files (CRLF, '#' header lines, whitespace separated): Robot{N}_Odometry.dat (time v omega),
// Robot{N}_Measurement.dat (time barcode range bearing), Robot{N}_Groundtruth.dat (time x y
// heading; Vicon), Landmark_Groundtruth.dat (subject x y sx sy), Barcodes.dat (subject barcode).
// Subjects 1-5 are robots, 6-20 landmarks.

#include <array>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "vtb/localization/particle_filter.hpp"

namespace vtb::localization::mrclam {

struct OdometryRecord {
  double t, v, omega;
};
struct MeasurementRecord {
  double t;
  int barcode;
  double range, bearing;
};
struct GroundTruthRecord {
  double t, x, y, theta;
};
struct LandmarkTruth {
  int subject;
  double x, y, sx, sy;
};

struct RobotLog {
  std::vector<OdometryRecord> odometry;
  std::vector<MeasurementRecord> measurements;
  std::vector<GroundTruthRecord> ground_truth;
};

struct Dataset {
  std::vector<LandmarkTruth> landmarks;
  std::map<int, int> subject_of_barcode;
  std::array<RobotLog, 5> robots;  // robot N at index N - 1
};

/// Reads the dataset directory; throws vtb::InputError (file and line) on malformed files.
[[nodiscard]] Dataset load(const std::filesystem::path& directory);

/// $VTB_DATA_DIR/mrclam/MRCLAM_Dataset6 (VTB_DATA_DIR defaults to /work/shared/data).
[[nodiscard]] std::filesystem::path default_directory();

enum class Identities { known, hidden };
[[nodiscard]] const char* to_string(Identities identities);

struct EvalOptions {
  ParticleFilterOptions filter;     ///< see tuned_filter_options()
  double sigma_range_m = 0.08;      ///< range 1-sigma at 0 m
  double sigma_range_per_m = 0.02;  ///< plus this per metre of range
  double sigma_bearing_rad = 0.012;  ///< bearing 1-sigma
  double map_sigma_xy_m = 0.02;     ///< map position sigma (the survey's is ~0.3 mm)
  double arena_margin_m = 1.5;      ///< global-init area = landmark bounding box + margin
  /// The odometry files log velocity *commands*; the robots follow them about 0.2-0.3 s later
  /// (found with mrclam_eval --calibrate: heading change vs ground truth). Records are applied
  /// this much later than their time stamps.
  double odometry_delay_s = 0.25;
  /// Sightings are applied this much before their time stamps (camera latency) [s].
  double sighting_delay_s = 0.0;
  double max_predict_step_s = 0.1;  ///< odometry is integrated into increments of at most this
  double group_window_s = 1e-3;     ///< sightings closer in time than this form one local map
  double duration_s = std::numeric_limits<double>::infinity();  ///< evaluate the first seconds only
  double max_ground_truth_gap_s = 0.3;  ///< skip evaluation times inside larger Vicon gaps
  std::string trace_path;  ///< if set: CSV of t, error, heading error, mode per evaluated estimate
};

/// The options the evaluation uses by default.
[[nodiscard]] EvalOptions tuned_options();

struct EvalResult {
  int robot = 0;
  Identities identities = Identities::known;
  bool converged = false;
  double convergence_time_s = 0.0;  ///< since the robot's first odometry record
  double error_at_convergence_m = 0.0;
  double rmse_m = 0.0;
  double median_m = 0.0;
  double max_m = 0.0;
  double p95_m = 0.0;
  double final_error_m = 0.0;  ///< at the last evaluated estimate
  double heading_rmse_rad = 0.0;
  std::size_t samples = 0;     ///< evaluated estimates after the first convergence
  std::size_t local_maps = 0;  ///< updates
  std::size_t ignored_sightings = 0;  ///< other robots / unknown barcodes
  double runtime_s = 0.0;
  ParticleFilterSummary summary;
};

[[nodiscard]] EvalResult evaluate(const Dataset& data, int robot, Identities identities, const EvalOptions& options);

}  // namespace vtb::localization::mrclam
