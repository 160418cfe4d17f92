#pragma once
// The data-set importers' per-line parsers: pure functions from one line of text (any bytes) to
// its fields, or an InputError at `where` that quotes a bounded, escaped excerpt of the bad field.
// They know nothing of files, recordings or sensor types (only vtb::core), so that they can be
// fuzzed alone (fuzz/importer_lines_fuzz.cpp) and tested on strings.
//
// Plausibility bounds. A value that is a finite number but absurd for the data sets these
// importers read is an error at its line, before anything downstream can overflow (a velocity
// of 1e308 integrated over a second is +inf, which JSON cannot hold):
//  - speeds |v| <= kMaxSpeedMps (100 m/s = 360 km/h: far above any rover, robot or car logged);
//  - turn rates |w| <= kMaxTurnRateRadps (100 rad/s, 16 turns per second);
//  - positions |x|, |y| <= kMaxCoordinateM (1e8 m: UTM northings and any local frame fit);
//  - ranges 0 <= r <= kMaxRangeM (1e5 m) for sightings and tree detections, diameters 0..100 m;
//  - bearings |b| <= 2 pi (MRCLAM) or 0..pi (Victoria Park), angles (orientations) finite;
//  - times 0 <= t <= kMaxTimeS (9.2e9 s, the largest whole second an int64 ns time holds).
// A dead-reckoned pose that leaves kMaxCoordinateM is an error at the line that moved it there.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "vtb/core/error.hpp"
#include "vtb/core/geometry.hpp"
#include "vtb/core/time.hpp"

namespace vtb::record::detail {

inline constexpr double kMaxSpeedMps = 100.0;
inline constexpr double kMaxTurnRateRadps = 100.0;
inline constexpr double kMaxCoordinateM = 1e8;
inline constexpr double kMaxRangeM = 1e5;
inline constexpr double kMaxDiameterM = 100.0;
inline constexpr double kMaxTimeS = 9.2e9;
/// Lines longer than this are refused (a FLASER line of 100 000 readings is ~0.7 MB).
inline constexpr std::size_t kMaxLineBytes = std::size_t{4} << 20;

// ---- fields -----------------------------------------------------------------------------------------

/// Whitespace-separated fields of a line (space, tab, CR).
[[nodiscard]] std::vector<std::string_view> split_fields(std::string_view line);
/// The same into `fields` (cleared first), for a loop that reuses it.
void split_fields(std::string_view line, std::vector<std::string_view>& fields);
/// True if the line is blank (space, tab, CR only) or its first other character is '#'.
[[nodiscard]] bool is_blank_or_comment(std::string_view line);

/// Throws InputError at `where` unless `fields` has exactly `expected` entries.
void expect_fields(const std::vector<std::string_view>& fields, std::size_t expected, const SourceLocation& where,
                   std::string_view what);
/// A finite number (a leading '+' is allowed). InputError at `where` naming `column` otherwise.
[[nodiscard]] double parse_number(std::string_view text, const SourceLocation& where, std::string_view column);
/// parse_number, and |value| <= max_abs (`unit` goes into the message: "m/s").
[[nodiscard]] double parse_bounded(std::string_view text, const SourceLocation& where, std::string_view column,
                                   double max_abs, std::string_view unit);
[[nodiscard]] long long parse_integer(std::string_view text, const SourceLocation& where, std::string_view column);
/// Decimal seconds ("1248444187.156") to ns, exactly (rounded half up at the ns digit). Times
/// must be in 0 .. kMaxTimeS s.
[[nodiscard]] TimeNs parse_time_ns(std::string_view text, const SourceLocation& where, std::string_view column);
/// Throws InputError at `where` unless the pose is within kMaxCoordinateM (and finite).
void check_dead_reckoned(const Pose2& pose, const SourceLocation& where);

// ---- CARMEN -----------------------------------------------------------------------------------------

/// One data line of a CARMEN log.
struct CarmenLine {
  enum class Kind {
    kLaser,     ///< FLASER: ranges_m, time
    kOdometry,  ///< ODOM: pose, tv, rv, time
    kParam,     ///< PARAM: name, value (value_is_utf8 false: not kept)
    kOther,     ///< any other message: name
  };
  Kind kind = Kind::kOther;
  std::string_view name;  ///< the message name (kOther) or the parameter name (kParam)
  std::string_view value;
  bool value_is_utf8 = true;
  std::vector<double> ranges_m;  ///< FLASER readings as logged (finite; the importer maps no-return codes)
  Pose2 pose;                    ///< ODOM x, y, theta
  double tv_mps = 0.0;
  double rv_radps = 0.0;
  TimeNs time = 0;  ///< ipc_timestamp
};
/// Parses a data line (not blank, not a comment) into `out` (its buffers reused). Message names
/// are 1..64 letters, digits, '-' or '_'. Throws InputError at `where`.
void parse_carmen_line(std::string_view line, const SourceLocation& where, CarmenLine& out);

// ---- MRCLAM -----------------------------------------------------------------------------------------

struct MrclamBarcodeLine {
  int subject = 0;
  int barcode = 0;
};
struct MrclamLandmarkLine {
  int subject = 0;
  double x_m = 0.0, y_m = 0.0, sigma_x_m = 0.0, sigma_y_m = 0.0;
};
struct MrclamTruthLine {
  TimeNs time = 0;
  double x_m = 0.0, y_m = 0.0, theta_rad = 0.0;
};
struct MrclamOdometryLine {
  TimeNs time = 0;
  double v_mps = 0.0, w_radps = 0.0;
};
struct MrclamMeasurementLine {
  TimeNs time = 0;
  long long barcode = 0;
  double range_m = 0.0, bearing_rad = 0.0;
};
[[nodiscard]] MrclamBarcodeLine parse_mrclam_barcode_line(std::string_view line, const SourceLocation& where);
[[nodiscard]] MrclamLandmarkLine parse_mrclam_landmark_line(std::string_view line, const SourceLocation& where);
[[nodiscard]] MrclamTruthLine parse_mrclam_truth_line(std::string_view line, const SourceLocation& where);
[[nodiscard]] MrclamOdometryLine parse_mrclam_odometry_line(std::string_view line, const SourceLocation& where);
[[nodiscard]] MrclamMeasurementLine parse_mrclam_measurement_line(std::string_view line, const SourceLocation& where);

// ---- Victoria Park ----------------------------------------------------------------------------------

struct VpOdometryLine {
  TimeNs time = 0;
  double speed_mps = 0.0, steering_rad = 0.0;
};
struct VpGpsLine {
  TimeNs time = 0;
  double x_m = 0.0, y_m = 0.0;
};
struct VpLaserTimeLine {
  long long index = 0;
  TimeNs time = 0;
};
struct VpTreeLine {
  long long index = 0;
  TimeNs time = 0;
  double range_m = 0.0, bearing_rad = 0.0, diameter_m = 0.0;
};
[[nodiscard]] VpOdometryLine parse_vp_odometry_line(std::string_view line, const SourceLocation& where);
[[nodiscard]] VpGpsLine parse_vp_gps_line(std::string_view line, const SourceLocation& where);
[[nodiscard]] VpLaserTimeLine parse_vp_laser_time_line(std::string_view line, const SourceLocation& where);
[[nodiscard]] VpTreeLine parse_vp_tree_line(std::string_view line, const SourceLocation& where);

}  // namespace vtb::record::detail
