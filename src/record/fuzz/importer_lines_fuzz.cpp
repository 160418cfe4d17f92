// libFuzzer harness for the data-set importers' line parsers (importers/line_parsers.hpp):
// CARMEN, MRCLAM and Victoria Park lines as pure functions of a string.
// Input: the first byte picks the parser (its value modulo 12: '0' CARMEN, '1'..'5' MRCLAM
// barcodes / landmarks / truth / odometry / measurements, '6'..'9' Victoria Park odometry / GPS /
// laser times / trees, ':' times alone, ';' every parser on every line); the rest is text, split
// into lines at '\n' as the importers' LineSource does (a CR before it dropped, blank and '#'
// lines skipped). The only acceptable failure is vtb::InputError, and its message must be valid
// UTF-8 of bounded size; a parsed line must hold finite numbers within the documented bounds.
// Anything else (a crash, a sanitizer report, another exception, a broken check) is a finding.
//
// Build (clang only; the parsers are compiled into the harness with vtb_core alone):
//   cmake -S . -B build/fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DVTB_BUILD_FUZZ=ON \
//         -DVTB_BUILD_TESTS=OFF -DVTB_BUILD_BENCH=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo \
//         -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
//   ninja -C build/fuzz importer_lines_fuzz
// Run (new inputs go to the first directory, so keep the checked-in seeds second):
//   mkdir -p /tmp/lines_corpus && build/fuzz/src/record/importer_lines_fuzz -max_total_time=60 \
//       -max_len=8192 /tmp/lines_corpus src/record/fuzz/corpus

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <string_view>

#include "../importers/line_parsers.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/excerpt.hpp"

namespace {

using namespace vtb::record::detail;

void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "importer_lines_fuzz: check failed: %s\n", what);
    std::abort();
  }
}

void check_time(vtb::TimeNs t) { check(t >= 0 && t <= static_cast<vtb::TimeNs>(kMaxTimeS * 1e9) + 1'000'000'000, "time in range"); }
void check_finite(double v, double max_abs, const char* what) { check(std::isfinite(v) && std::abs(v) <= max_abs, what); }

void parse_one(unsigned parser, std::string_view line, const vtb::SourceLocation& where) {
  switch (parser) {
    case 0: {
      static CarmenLine parsed;
      parse_carmen_line(line, where, parsed);
      if (parsed.kind == CarmenLine::Kind::kLaser) {
        check(!parsed.ranges_m.empty() && parsed.ranges_m.size() <= 100000, "beam count");
        for (double r : parsed.ranges_m) check(std::isfinite(r), "finite range");
        check_time(parsed.time);
      } else if (parsed.kind == CarmenLine::Kind::kOdometry) {
        check_finite(parsed.pose.x, kMaxCoordinateM, "odom x");
        check_finite(parsed.pose.y, kMaxCoordinateM, "odom y");
        check(std::isfinite(parsed.pose.theta), "odom theta");
        check_finite(parsed.tv_mps, kMaxSpeedMps, "tv");
        check_finite(parsed.rv_radps, kMaxTurnRateRadps, "rv");
        check_time(parsed.time);
      } else {
        check(!parsed.name.empty(), "a name");
      }
      break;
    }
    case 1: (void)parse_mrclam_barcode_line(line, where); break;
    case 2: {
      const auto l = parse_mrclam_landmark_line(line, where);
      check_finite(l.x_m, kMaxCoordinateM, "landmark x");
      check(l.sigma_x_m >= 0.0 && l.sigma_y_m >= 0.0, "sigma >= 0");
      break;
    }
    case 3: {
      const auto l = parse_mrclam_truth_line(line, where);
      check_time(l.time);
      check_finite(l.y_m, kMaxCoordinateM, "truth y");
      check(std::isfinite(l.theta_rad), "truth theta");
      break;
    }
    case 4: {
      const auto l = parse_mrclam_odometry_line(line, where);
      check_time(l.time);
      check_finite(l.v_mps, kMaxSpeedMps, "v");
      check_finite(l.w_radps, kMaxTurnRateRadps, "w");
      break;
    }
    case 5: {
      const auto l = parse_mrclam_measurement_line(line, where);
      check_time(l.time);
      check(l.range_m >= 0.0 && l.range_m <= kMaxRangeM, "range");
      check_finite(l.bearing_rad, 7.0, "bearing");
      break;
    }
    case 6: {
      const auto l = parse_vp_odometry_line(line, where);
      check_time(l.time);
      check_finite(l.speed_mps, kMaxSpeedMps, "speed");
      check(std::abs(l.steering_rad) < 1.2, "steering");
      break;
    }
    case 7: {
      const auto l = parse_vp_gps_line(line, where);
      check_time(l.time);
      check_finite(l.x_m, kMaxCoordinateM, "gps x");
      break;
    }
    case 8: check_time(parse_vp_laser_time_line(line, where).time); break;
    case 9: {
      const auto l = parse_vp_tree_line(line, where);
      check_time(l.time);
      check(l.range_m >= 0.0 && l.diameter_m >= 0.0 && l.diameter_m <= kMaxDiameterM, "tree range, diameter");
      break;
    }
    case 10: check_time(parse_time_ns(line, where, "time")); break;
    default: break;
  }
}

void parse_checked(unsigned parser, std::string_view line, const vtb::SourceLocation& where) {
  try {
    parse_one(parser, line, where);
  } catch (const vtb::InputError& e) {
    const std::string_view what = e.what();
    check(vtb::is_valid_utf8(what), "an error message is valid UTF-8");
    check(what.size() <= 1024, "an error message is short (a bounded excerpt)");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const unsigned parser = data[0] % 12U;
  const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
  const vtb::SourceLocation where{"fuzz.txt", 1, 0};
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (!is_blank_or_comment(line)) {
      if (parser == 11) {
        for (unsigned p = 0; p < 11; ++p) parse_checked(p, line, where);
      } else {
        parse_checked(parser, line, where);
      }
    }
    pos = end + 1;
  }
  return 0;
}
