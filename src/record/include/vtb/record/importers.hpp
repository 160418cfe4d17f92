#pragma once
// Importers of real data sets into vtb recordings (see recording.hpp for the conventions).
//
//   vtb::record::MrclamOptions options;
//   options.dataset_dir = "/data/mrclam/MRCLAM_Dataset6";
//   options.robot = 1;
//   options.common.output = "mrclam-r1.mcap";
//   const vtb::record::ImportSummary summary = vtb::record::import_mrclam(options);
//   std::cout << summary.report();
//
// Every importer reads the data set's text files line by line, writes one vtb recording through
// RecordingWriter (topic "component.port", JSON {"frame", "data"} messages) and adds the metadata
// record "vtb.import" (format, source files, options, counts). Times become log times in ns,
// parsed from the decimal text exactly (no double rounding of large unix times).
//
// Errors: a missing file names its path; a malformed line (wrong column count, a field that is
// not a finite number or not a plausible one (importers/line_parsers.hpp states the bounds), time
// going backwards on a topic by more than `time_tolerance_s`, bytes where a message name is
// expected) throws vtb::InputError "file:line: ..." quoting a bounded, escaped excerpt. A required
// file without data lines is an InputError naming it; an optional one gives a warning
// (ImportSummary::warnings). Lines that are well-formed but cannot be used (e.g. an unknown
// barcode) are skipped and counted per reason in the summary.
//
// Files: every input is noted (vtb/core/input_file.hpp) before the output is opened, and an output
// that is an input (through symlinks, `..` or a hard link) is refused (InputError). The recording
// is written to a temporary file beside the output and renamed into place when it is complete:
// a failed import leaves the output path as it was.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "vtb/core/time.hpp"
#include "vtb/mcap/writer.hpp"

namespace vtb::record {

/// Called now and then during an import with the data lines read so far and the fraction of the
/// input consumed (0..1, by bytes; for .bz2 files by compressed bytes).
using ImportProgress = std::function<void(std::uint64_t lines, double fraction)>;

/// What an import wrote and what it left out.
struct ImportSummary {
  std::string format;                                ///< "mrclam", "carmen", "victoria-park"
  std::filesystem::path output;                      ///< the recording written
  std::vector<std::string> source_files;             ///< every file read
  std::map<std::string, std::uint64_t> messages;     ///< messages written per topic
  std::map<std::string, std::uint64_t> skipped;      ///< data lines not imported, per reason
  std::map<std::string, std::uint64_t> counters;     ///< other counts (e.g. beams without return)
  std::vector<std::string> attachments;              ///< attachment names written
  /// Legal but surely unintended input (an empty optional file); the command prints them to stderr.
  std::vector<std::string> warnings;
  std::uint64_t lines = 0;                           ///< data lines read (comments excluded)
  /// Samples stamped before the latest earlier sample of their topic, within the tolerance. They
  /// are written with their own stamps; RecordingReader returns them in log-time order. (The
  /// intel log has ~600 lines per topic stamped up to 0.9 s ahead of their place in the file;
  /// every line after such a line until time catches up counts here.)
  std::uint64_t out_of_order = 0;
  TimeNs start_time = 0;  ///< earliest log time written
  TimeNs end_time = 0;    ///< latest log time written
  double wall_time_s = 0.0;

  [[nodiscard]] std::uint64_t message_total() const;
  [[nodiscard]] std::uint64_t skipped_total() const;
  [[nodiscard]] nlohmann::json to_json() const;
  /// A few human-readable lines: per-topic counts, skipped lines with reasons, time range.
  [[nodiscard]] std::string report() const;
};

/// Options every importer shares.
struct ImportOptions {
  std::filesystem::path output;  ///< the .mcap file to write (required; replaced on success; never an input)
  /// A sample may be stamped up to this long before the latest earlier sample of its topic [s];
  /// it is then kept and counted in ImportSummary::out_of_order. Further back is an InputError.
  double time_tolerance_s = 1.0;
  /// Stop after this many data lines of the main input file (0 = all); for quick partial imports.
  std::uint64_t max_lines = 0;
  /// Print progress every this many data lines (0 = never).
  std::uint64_t progress_every_lines = 200'000;
  ImportProgress progress;       ///< may be empty
  mcap::WriterOptions writer;    ///< compression, chunking

  /// Throws InputError naming the field.
  void validate() const;
};

// ---- UTIAS MRCLAM ---------------------------------------------------------------------------------

/// Imports one robot of a MRCLAM data set (K. Leung et al., IJRR 2011) from the folder holding
/// Barcodes.dat, Landmark_Groundtruth.dat and RobotN_{Odometry,Measurement,Groundtruth}.dat.
///
/// Topics:
///  - "odometry.odom" (vtb.Odometry, frame "odom", one per odometry line): the commanded forward
///    speed and yaw rate of that line, with the pose dead-reckoned by the importer. The command is
///    held (zero-order hold) until the next line, also across the up-to-1-s gaps of the log: the
///    pose at line k is the pose at line k-1 moved along the arc of command k-1 for t_k - t_{k-1}.
///    distance_m accumulates |v|·dt.
///  - "sightings.landmarks" (vtb.LandmarkObservations, frame "base_link"): the range-bearing lines of
///    one timestamp grouped into one message; barcode -> subject via Barcodes.dat; identity =
///    subject; class "tube" for subjects 6..20 (the landmark tubes), "robot" for 1..5; covariance
///    from `range_sigma_m` / `bearing_sigma_rad`. Lines with barcodes Barcodes.dat does not list
///    are skipped (Dataset6 has three: 34, 43, 50).
///  - "truth.pose" (vtb.Pose3DWithCovariance, frame "map", one per ground-truth line): Vicon pose
///    x, y, z = 0, yaw quaternion (w, x, y, z) = (cos θ/2, 0, 0, sin θ/2), zero covariance.
/// No fixed frames ("vtb.frames" is empty: the sightings are in base_link already).
/// Attachment "map.csv" (text/csv): the surveyed landmark tubes in the landmark-map CSV format
/// `id,class,x,y,z,diameter,height,sigma_xy` (id = subject, class "tube", z = 0, diameter =
/// `tube_diameter_m`, height 0 = unknown, sigma_xy = sqrt((σx² + σy²)/2) of the file's std columns).
struct MrclamOptions {
  std::filesystem::path dataset_dir;  ///< the MRCLAM_DatasetN folder (required)
  int robot = 1;                      ///< robot number, 1..5
  /// Range noise of a sighting [m]. Default: between the MAD-based (0.13 m) and the plain (0.18 m)
  /// σ of Dataset6's landmark sightings against Vicon truth and the surveyed map (all 5 robots).
  double range_sigma_m = 0.15;
  /// Bearing noise of a sighting [rad]. Same fit: MAD-based σ 0.009 rad, plain σ 0.07 rad (heavy
  /// tails); 0.03 rad is a compromise that keeps outliers plausible.
  double bearing_sigma_rad = 0.03;
  /// Tube diameter written to map.csv [m]. The data files do not give it; 0.1 m is an assumption
  /// bounded by the closest pair of tubes in Landmark_Groundtruth.dat (0.18 m apart).
  double tube_diameter_m = 0.1;
  /// Start the dead-reckoned pose at the ground-truth pose at the first odometry time instead of
  /// at (0, 0, 0).
  bool odometry_from_truth = false;
  ImportOptions common;

  void validate() const;
};
[[nodiscard]] ImportSummary import_mrclam(const MrclamOptions& options);

/// Barcodes.dat: barcode number -> subject number. Throws InputError "file:line: ...".
[[nodiscard]] std::map<int, int> read_mrclam_barcodes(const std::filesystem::path& path);

/// One surveyed landmark of Landmark_Groundtruth.dat.
struct MrclamLandmark {
  int subject = 0;
  double x_m = 0.0;
  double y_m = 0.0;
  double sigma_x_m = 0.0;
  double sigma_y_m = 0.0;
};
[[nodiscard]] std::vector<MrclamLandmark> read_mrclam_landmarks(const std::filesystem::path& path);
/// The landmark map in the CSV format above.
[[nodiscard]] std::string mrclam_map_csv(const std::vector<MrclamLandmark>& landmarks, double tube_diameter_m);

// ---- CARMEN logs ----------------------------------------------------------------------------------

/// Imports a CARMEN log (.clf, or .clf.bz2 decompressed with libbz2), e.g. the Freiburg/Radish
/// intel.clf and fr079.clf.
///
/// Topics (log time = the line's ipc_timestamp):
///  - "laser.scan" (vtb.LaserScan, frame "laser", one per FLASER line): n beams at azimuths
///    -fov/2 + i·fov/m, m = n for an even beam count (180 -> 1°, 360 -> 0.5°) and n-1 for an odd
///    one (181, 361: both ends included); ranges >= `range_max_m` (the SICK max-range codes 81.83 /
///    81.91 m of these logs) or <= 0 become +inf (no return); elevation, reflectivity, incidence
///    0; object id 0; hit class none. The FLASER line's own laser/odometry poses are not imported.
///  - "odometry.odom" (vtb.Odometry, frame "odom", one per ODOM line): tv, rv, the logged pose
///    (x, y, theta); distance_m accumulates the distance between consecutive logged poses.
/// PARAM lines go into the metadata record "carmen.params"; other messages (RLASER, TRUEPOS,
/// SYNC, NMEA-...) are skipped and counted. Fixed frames ("vtb.frames"): base_link -> laser at the
/// front laser's mount, PARAM robot_frontlaser_offset (forward), robot_frontlaser_side_offset
/// (left) and robot_frontlaser_angular_offset (yaw), each 0 when the log does not give it.
struct CarmenOptions {
  std::filesystem::path log;  ///< the .clf or .clf.bz2 file (required)
  /// Readings at or above this are no-return codes [m]; also the scan's range_max_m. Default: the
  /// 80 m maximum range of the SICK LMS 2xx (the logs write 81.83 or 81.91 m for "no return").
  double range_max_m = 80.0;
  double fov_deg = 180.0;  ///< field of view of the FLASER beams [deg]
  ImportOptions common;

  void validate() const;
};
[[nodiscard]] ImportSummary import_carmen(const CarmenOptions& options);

// ---- ACFR Victoria Park ---------------------------------------------------------------------------

/// Imports the Victoria Park data set (Guivant & Nebot) from the text conversions vp_odometry.txt
/// (time_s speed_mps steering_rad), vp_gps.txt (time_s x_m y_m), vp_laser_times.txt (scan_index
/// time_s) and vp_tree_detections.txt (scan_index time_s range_m bearing_rad diameter_m).
///
/// Vehicle model (Guivant & Nebot 2001; info.txt): wheelbase L = 2.83 m, the encoder on the rear
/// left wheel H = 0.76 m left of the rear-axle centre, the laser a = 0.95 m ahead of the front axle
/// (L + a = 3.78 m ahead of the rear axle) and b = 0.5 m to the left. base_link is the rear-axle
/// centre (x forward, y left).
///
/// Topics:
///  - "odometry.odom" (vtb.Odometry, frame "odom", one per line): v = v_e / (1 - tan(α)·H/L), the
///    rear-axle-centre speed from the encoder speed v_e and steering α; ω = v·tan(α)/L; the pose of
///    the rear-axle centre dead-reckoned with the previous line's (v, ω) held until this line.
///  - "gps.fix" (vtb.GpsFix, frame "map", status fix, one per line): position (x, y, 0) in the
///    data set's local metres; covariance diag(σ², σ², (100 m)²) with σ = `gps_sigma_m` (z is not
///    measured). The receiver had dropouts and jumps (info.txt); they are imported as they are.
///  - "trees.landmarks" (vtb.LandmarkObservations, frame "base_link", one per laser scan of
///    vp_laser_times.txt, empty when detectTreesI16 found nothing): class "tree", identity -1,
///    diameter from the detection. The laser's bearing runs 0..π counter-clockwise from the
///    vehicle's right with π/2 = forward (info.txt: beam k at (k-1)/2 degrees; the file header:
///    "pi/2=forward; subtract pi/2"), so the laser-frame bearing is bearing - π/2 (left positive).
///    With `trees_in_laser_frame` false (default) the position is then moved into base_link by the
///    laser offset (3.78, 0.5) m and range/bearing recomputed from it; the covariance is that of
///    the laser-frame range/bearing (a translation does not change it). With it true the trees
///    stay in frame "laser".
/// Fixed frames ("vtb.frames"): base_link -> laser at (laser_x_m, laser_y_m, 0).
struct VictoriaParkOptions {
  std::filesystem::path dataset_dir;  ///< the folder with the vp_*.txt files (required)
  double wheelbase_m = 2.83;          ///< L
  double encoder_offset_m = 0.76;     ///< H: rear-left encoder wheel to the rear-axle centre
  double laser_x_m = 2.83 + 0.95;     ///< L + a: laser ahead of the rear-axle centre
  double laser_y_m = 0.5;             ///< b: laser left of the centre line
  bool trees_in_laser_frame = false;  ///< keep tree positions in the laser frame (no offset)
  /// Range and bearing noise of a tree detection [m, rad]: uncalibrated conventional values.
  double tree_range_sigma_m = 0.5;
  double tree_bearing_sigma_rad = 0.035;
  double gps_sigma_m = 2.0;           ///< horizontal σ per axis of a GPS fix [m] (uncalibrated)
  ImportOptions common;

  void validate() const;
};
[[nodiscard]] ImportSummary import_victoria_park(const VictoriaParkOptions& options);

}  // namespace vtb::record
