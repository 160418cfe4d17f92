#include "line_parsers.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <system_error>

#include "vtb/core/excerpt.hpp"

namespace vtb::record::detail {

namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r'; }

}  // namespace

// ---- fields -----------------------------------------------------------------------------------------

void split_fields(std::string_view line, std::vector<std::string_view>& fields) {
  fields.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  split_fields(line, fields);
  return fields;
}

bool is_blank_or_comment(std::string_view line) {
  const auto it = std::find_if(line.begin(), line.end(), [](char c) { return !is_space(c); });
  return it == line.end() || *it == '#';
}

void expect_fields(const std::vector<std::string_view>& fields, std::size_t expected, const SourceLocation& where,
                   std::string_view what) {
  if (fields.size() != expected) {
    throw InputError(fmt::format("{} needs {} columns, found {}", what, expected, fields.size()), where);
  }
}

double parse_number(std::string_view text, const SourceLocation& where, std::string_view column) {
  double value = 0.0;
  const char* begin = text.data();
  if (!text.empty() && text.front() == '+') ++begin;
  const auto [ptr, ec] = std::from_chars(begin, text.data() + text.size(), value);
  if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(value)) {
    throw InputError(fmt::format("{}: {} is not a finite number", column, quote_excerpt(text)), where);
  }
  return value;
}

double parse_bounded(std::string_view text, const SourceLocation& where, std::string_view column, double max_abs,
                     std::string_view unit) {
  const double value = parse_number(text, where, column);
  if (std::abs(value) > max_abs) {
    throw InputError(fmt::format("{}: {} {} is not plausible (more than {:g} {} in magnitude)", column,
                                 quote_excerpt(text), unit, max_abs, unit),
                     where, "fix or remove the line");
  }
  return value;
}

long long parse_integer(std::string_view text, const SourceLocation& where, std::string_view column) {
  long long value = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || ptr != text.data() + text.size()) {
    throw InputError(fmt::format("{}: {} is not an integer", column, quote_excerpt(text)), where);
  }
  return value;
}

TimeNs parse_time_ns(std::string_view text, const SourceLocation& where, std::string_view column) {
  // Plain decimal: digits [. digits]. Anything else (exponent, sign) goes through the double path.
  const auto dot = text.find('.');
  const std::string_view whole = text.substr(0, dot);
  const std::string_view frac = dot == std::string_view::npos ? std::string_view{} : text.substr(dot + 1);
  const auto all_digits = [](std::string_view s) {
    return std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  constexpr auto kMaxWholeSeconds = static_cast<TimeNs>(kMaxTimeS);
  if (!whole.empty() && whole.size() <= 10 && all_digits(whole) && all_digits(frac)) {
    TimeNs seconds = 0;
    for (char c : whole) seconds = seconds * 10 + (c - '0');
    if (seconds < kMaxWholeSeconds) {  // 10 digits could be 9.99e9 s: more than an int64 of ns holds
      TimeNs ns = 0;
      for (std::size_t i = 0; i < 9; ++i) ns = ns * 10 + (i < frac.size() ? frac[i] - '0' : 0);
      if (frac.size() > 9 && frac[9] >= '5') ++ns;
      return seconds * kNsPerSecond + ns;
    }
  }
  const double value = parse_number(text, where, column);
  if (value < 0.0) throw InputError(fmt::format("{}: time {} is negative", column, quote_excerpt(text)), where);
  if (value > kMaxTimeS) {
    throw InputError(fmt::format("{}: time {} s is out of range (0 .. {:g} s)", column, quote_excerpt(text), kMaxTimeS),
                     where);
  }
  return seconds_to_ns(value);
}

void check_dead_reckoned(const Pose2& pose, const SourceLocation& where) {
  if (!(std::abs(pose.x) <= kMaxCoordinateM) || !(std::abs(pose.y) <= kMaxCoordinateM) || !std::isfinite(pose.theta)) {
    throw InputError(fmt::format("the dead-reckoned pose ({:g}, {:g}) m leaves the plausible range of {:g} m", pose.x,
                                 pose.y, kMaxCoordinateM),
                     where, "check the velocities and times of the lines before this one");
  }
}

// ---- CARMEN -----------------------------------------------------------------------------------------

namespace {

bool is_message_name(std::string_view s) {
  return !s.empty() && s.size() <= 64 && std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
}

}  // namespace

void parse_carmen_line(std::string_view line, const SourceLocation& where, CarmenLine& out) {
  thread_local std::vector<std::string_view> f;
  split_fields(line, f);
  if (f.empty()) throw InputError("a blank line where a CARMEN message was expected", where);
  const std::string_view kind = f.front();
  if (!is_message_name(kind)) {
    throw InputError(fmt::format("{} is not a CARMEN message name (1 to 64 letters, digits, '-' or '_')",
                                 quote_excerpt(kind)),
                     where, "is this a CARMEN log? fix or remove the line");
  }
  out.name = kind;
  out.value = {};
  out.value_is_utf8 = true;
  if (kind == "FLASER") {
    out.kind = CarmenLine::Kind::kLaser;
    if (f.size() < 2) throw InputError("FLASER line without a beam count", where);
    const auto n = parse_integer(f[1], where, "num_readings");
    if (n < 1 || n > 100000) throw InputError(fmt::format("num_readings {} out of range (1 .. 100000)", n), where);
    const auto beams = static_cast<std::size_t>(n);
    // FLASER n r_1..r_n x y theta odom_x odom_y odom_theta ipc_timestamp ipc_hostname logger_timestamp
    expect_fields(f, beams + 11, where, fmt::format("a FLASER line with {} readings", beams));
    out.ranges_m.resize(beams);
    for (std::size_t i = 0; i < beams; ++i) {
      out.ranges_m[i] = parse_number(f[2 + i], where, fmt::format("range reading {}", i + 1));
    }
    for (std::size_t k = 0; k < 6; ++k) (void)parse_number(f[2 + beams + k], where, "laser/odometry pose");
    out.time = parse_time_ns(f[beams + 8], where, "ipc_timestamp");
  } else if (kind == "ODOM") {
    out.kind = CarmenLine::Kind::kOdometry;
    // ODOM x y theta tv rv accel ipc_timestamp ipc_hostname logger_timestamp
    expect_fields(f, 10, where, "an ODOM line (ODOM x y theta tv rv accel ipc_timestamp host logger_timestamp)");
    out.pose.x = parse_bounded(f[1], where, "x", kMaxCoordinateM, "m");
    out.pose.y = parse_bounded(f[2], where, "y", kMaxCoordinateM, "m");
    out.pose.theta = parse_number(f[3], where, "theta");
    out.tv_mps = parse_bounded(f[4], where, "tv", kMaxSpeedMps, "m/s");
    out.rv_radps = parse_bounded(f[5], where, "rv", kMaxTurnRateRadps, "rad/s");
    (void)parse_number(f[6], where, "accel");
    out.time = parse_time_ns(f[7], where, "ipc_timestamp");
  } else if (kind == "PARAM") {
    out.kind = CarmenLine::Kind::kParam;
    if (f.size() < 3) throw InputError("PARAM line needs a name and a value", where);
    out.name = f[1];
    out.value = f[2];
    out.value_is_utf8 = is_valid_utf8(f[1]) && is_valid_utf8(f[2]);
  } else {
    out.kind = CarmenLine::Kind::kOther;
  }
}

// ---- MRCLAM -----------------------------------------------------------------------------------------

MrclamBarcodeLine parse_mrclam_barcode_line(std::string_view line, const SourceLocation& where) {
  const auto f = split_fields(line);
  expect_fields(f, 2, where, "a Barcodes.dat line (subject barcode)");
  const auto subject = parse_integer(f[0], where, "subject");
  const auto barcode = parse_integer(f[1], where, "barcode");
  if (subject < 1 || subject > 1000 || barcode < 0 || barcode > 1000000) {
    throw InputError(fmt::format("subject {} / barcode {} out of range", subject, barcode), where);
  }
  return {static_cast<int>(subject), static_cast<int>(barcode)};
}

MrclamLandmarkLine parse_mrclam_landmark_line(std::string_view line, const SourceLocation& where) {
  const auto f = split_fields(line);
  expect_fields(f, 5, where, "a Landmark_Groundtruth.dat line (subject x y x_std y_std)");
  MrclamLandmarkLine l;
  const auto subject = parse_integer(f[0], where, "subject");
  if (subject < 1 || subject > 1000) throw InputError(fmt::format("subject {} out of range", subject), where);
  l.subject = static_cast<int>(subject);
  l.x_m = parse_bounded(f[1], where, "x", kMaxCoordinateM, "m");
  l.y_m = parse_bounded(f[2], where, "y", kMaxCoordinateM, "m");
  l.sigma_x_m = parse_bounded(f[3], where, "x std-dev", kMaxRangeM, "m");
  l.sigma_y_m = parse_bounded(f[4], where, "y std-dev", kMaxRangeM, "m");
  if (l.sigma_x_m < 0.0 || l.sigma_y_m < 0.0) throw InputError("std-dev must be >= 0", where);
  return l;
}

MrclamTruthLine parse_mrclam_truth_line(std::string_view line, const SourceLocation& where) {
  const auto f = split_fields(line);
  expect_fields(f, 4, where, "a ground-truth line (time x y orientation)");
  MrclamTruthLine l;
  l.time = parse_time_ns(f[0], where, "time");
  l.x_m = parse_bounded(f[1], where, "x", kMaxCoordinateM, "m");
  l.y_m = parse_bounded(f[2], where, "y", kMaxCoordinateM, "m");
  l.theta_rad = parse_number(f[3], where, "orientation");
  return l;
}

MrclamOdometryLine parse_mrclam_odometry_line(std::string_view line, const SourceLocation& where) {
  const auto f = split_fields(line);
  expect_fields(f, 3, where, "an odometry line (time v w)");
  MrclamOdometryLine l;
  l.time = parse_time_ns(f[0], where, "time");
  l.v_mps = parse_bounded(f[1], where, "forward velocity", kMaxSpeedMps, "m/s");
  l.w_radps = parse_bounded(f[2], where, "angular velocity", kMaxTurnRateRadps, "rad/s");
  return l;
}

MrclamMeasurementLine parse_mrclam_measurement_line(std::string_view line, const SourceLocation& where) {
  const auto f = split_fields(line);
  expect_fields(f, 4, where, "a measurement line (time subject range bearing)");
  MrclamMeasurementLine l;
  l.time = parse_time_ns(f[0], where, "time");
  l.barcode = parse_integer(f[1], where, "barcode");
  l.range_m = parse_bounded(f[2], where, "range", kMaxRangeM, "m");
  l.bearing_rad = parse_bounded(f[3], where, "bearing", 2.0 * std::numbers::pi, "rad");
  if (l.range_m < 0.0) throw InputError(fmt::format("range {} is negative", l.range_m), where);
  return l;
}

// ---- Victoria Park ----------------------------------------------------------------------------------

VpOdometryLine parse_vp_odometry_line(std::string_view line, const SourceLocation& where) {
  const auto f = split_fields(line);
  expect_fields(f, 3, where, "an odometry line (time_s speed_mps steering_rad)");
  VpOdometryLine l;
  l.time = parse_time_ns(f[0], where, "time");
  l.speed_mps = parse_bounded(f[1], where, "speed", kMaxSpeedMps, "m/s");
  l.steering_rad = parse_number(f[2], where, "steering");
  if (std::abs(l.steering_rad) >= 1.2) {
    throw InputError(fmt::format("steering {} rad is not a plausible steering angle", l.steering_rad), where);
  }
  return l;
}

VpGpsLine parse_vp_gps_line(std::string_view line, const SourceLocation& where) {
  const auto f = split_fields(line);
  expect_fields(f, 3, where, "a GPS line (time_s x_m y_m)");
  VpGpsLine l;
  l.time = parse_time_ns(f[0], where, "time");
  l.x_m = parse_bounded(f[1], where, "x", kMaxCoordinateM, "m");
  l.y_m = parse_bounded(f[2], where, "y", kMaxCoordinateM, "m");
  return l;
}

VpLaserTimeLine parse_vp_laser_time_line(std::string_view line, const SourceLocation& where) {
  const auto f = split_fields(line);
  expect_fields(f, 2, where, "a laser-times line (scan_index time_s)");
  VpLaserTimeLine l;
  l.index = parse_integer(f[0], where, "scan_index");
  l.time = parse_time_ns(f[1], where, "time");
  return l;
}

VpTreeLine parse_vp_tree_line(std::string_view line, const SourceLocation& where) {
  const auto f = split_fields(line);
  expect_fields(f, 5, where, "a tree-detection line (scan_index time_s range_m bearing_rad diameter_m)");
  VpTreeLine l;
  l.index = parse_integer(f[0], where, "scan_index");
  l.time = parse_time_ns(f[1], where, "time");
  l.range_m = parse_bounded(f[2], where, "range", kMaxRangeM, "m");
  l.bearing_rad = parse_number(f[3], where, "bearing");
  l.diameter_m = parse_bounded(f[4], where, "diameter", kMaxDiameterM, "m");
  if (l.range_m < 0.0) throw InputError(fmt::format("range {} is negative", l.range_m), where);
  if (l.bearing_rad < -1e-6 || l.bearing_rad > std::numbers::pi + 1e-6) {
    throw InputError(fmt::format("bearing {} rad is outside the laser's 0..pi", l.bearing_rad), where);
  }
  if (l.diameter_m < 0.0) throw InputError(fmt::format("diameter {} is negative", l.diameter_m), where);
  return l;
}

}  // namespace vtb::record::detail
