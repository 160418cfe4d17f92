// Data-set importers on hand-made snippets: what they write, and malformed lines -> file:line.

#include <bzlib.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <string>
#include <vector>

#include "importers/import_support.hpp"
#include "vtb/board/registry.hpp"
#include "vtb/board/types.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/excerpt.hpp"
#include "vtb/core/input_file.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/record/importers.hpp"
#include "vtb/record/recording.hpp"
#include "vtb/sensors/types.hpp"

namespace {

namespace fs = std::filesystem;
using namespace vtb;
using namespace vtb::record;

fs::path scratch(const std::string& name) {
  clear_noted_input_files();  // the files of earlier tests are gone: their inodes may be reused
  const fs::path dir = fs::path(VTB_BINARY_DIR) / "test-output" / "importers" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

Registry registry() {
  Registry r;
  register_board_types(r);
  register_sensor_types(r);
  r.add_payload<LandmarkObservations>();
  return r;
}

template <class T>
std::vector<std::pair<TimeNs, T>> read_topic(const fs::path& path, const std::string& topic) {
  const Registry reg = registry();
  RecordingReader reader(path, reg);
  std::vector<std::pair<TimeNs, T>> out;
  auto cursor = reader.samples({topic});
  while (auto s = cursor.next()) out.emplace_back(s->sample.stamp, *static_cast<const T*>(s->sample.payload.get()));
  return out;
}

/// The frame of a topic's first sample.
std::string first_frame(const fs::path& path, const std::string& topic) {
  const Registry reg = registry();
  RecordingReader reader(path, reg);
  auto cursor = reader.samples({topic});
  const auto s = cursor.next();
  return s ? s->sample.frame.name() : std::string("<no sample>");
}

/// The recording's fixed frames (metadata vtb.frames).
FrameTree recorded_frames(const fs::path& path) {
  const Registry reg = registry();
  RecordingReader reader(path, reg);
  return reader.frames("replay");
}

/// Runs `f`, expects an InputError whose message contains every needle.
template <class F>
void expect_input_error(F&& f, const std::vector<std::string>& needles) {
  try {
    f();
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    for (const auto& n : needles) EXPECT_NE(what.find(n), std::string::npos) << "'" << n << "' not in: " << what;
  }
}

// ---- support ----------------------------------------------------------------------------------------

TEST(ImportSupport, ParsesDecimalTimesExactly) {
  const SourceLocation where{"f", 1, 0};
  EXPECT_EQ(detail::parse_time_ns("1248444187.156", where, "t"), 1248444187156000000LL);
  EXPECT_EQ(detail::parse_time_ns("976052857.337284", where, "t"), 976052857337284000LL);
  EXPECT_EQ(detail::parse_time_ns("21.94", where, "t"), 21940000000LL);
  EXPECT_EQ(detail::parse_time_ns("5", where, "t"), 5000000000LL);
  EXPECT_EQ(detail::parse_time_ns("0.0000000015", where, "t"), 2);
  EXPECT_THROW((void)detail::parse_time_ns("-1.0", where, "t"), InputError);
  EXPECT_THROW((void)detail::parse_time_ns("abc", where, "t"), InputError);
}

TEST(ImportSupport, ReadsPlainAndBz2LinesWithCrlf) {
  const fs::path dir = scratch("lines");
  const std::string text = "# header\r\n1 2\r\n\r\n3 4\r\nlast";
  write_file(dir / "a.txt", text);
  std::vector<char> compressed(text.size() + 600 + text.size() / 100);
  auto length = static_cast<unsigned>(compressed.size());
  ASSERT_EQ(BZ2_bzBuffToBuffCompress(compressed.data(), &length, const_cast<char*>(text.data()),
                                     static_cast<unsigned>(text.size()), 9, 0, 0),
            BZ_OK);
  write_file(dir / "a.txt.bz2", std::string(compressed.data(), length));
  for (const char* name : {"a.txt", "a.txt.bz2"}) {
    detail::LineSource in(dir / name);
    std::string line;
    std::vector<std::pair<int, std::string>> lines;
    while (in.next_data(line)) lines.emplace_back(in.line_number(), line);
    ASSERT_EQ(lines.size(), 3u) << name;
    EXPECT_EQ(lines[0], (std::pair<int, std::string>{2, "1 2"}));
    EXPECT_EQ(lines[1], (std::pair<int, std::string>{4, "3 4"}));
    EXPECT_EQ(lines[2], (std::pair<int, std::string>{5, "last"}));
    EXPECT_DOUBLE_EQ(in.fraction(), 1.0);
  }
  write_file(dir / "bad.bz2", "this is not bzip2");
  expect_input_error(
      [&] {
        detail::LineSource in(dir / "bad.bz2");
        std::string line;
        while (in.next(line)) {
        }
      },
      {"bad.bz2", "bzip2"});
  expect_input_error([&] { detail::LineSource in(dir / "missing.txt"); }, {"missing.txt", "no such file"});
}

// ---- MRCLAM -----------------------------------------------------------------------------------------

const std::string kHeader =
    "# UTIAS Multi-Robot Cooperative Localization and Mapping Dataset\r\n# produced by test\r\n# Format:\r\n# cols\r\n";

struct MrclamFixture {
  fs::path dir;
  std::string odometry = kHeader +
                         "100.000 \t 1.0 \t 0.0 \r\n"
                         "100.500 \t 1.0 \t 0.0 \r\n"
                         "101.500 \t 0.0 \t 0.5 \r\n"  // 1 s gap: the 1 m/s command is held
                         "102.500 \t 0.0 \t 0.0 \r\n";
  std::string measurement = kHeader +
                            "100.200 \t 63 \t 2.0 \t 0.1 \r\n"
                            "100.200 \t 14 \t 3.0 \t -0.2 \r\n"
                            "100.300 \t 99 \t 1.0 \t 0.0 \r\n"  // unknown barcode
                            "100.400 \t 63 \t 2.1 \t 0.1 \r\n";
  std::string truth = kHeader +
                      "99.900 \t 1.0 \t 2.0 \t 0.0 \r\n"
                      "100.100 \t 1.1 \t 2.0 \t 1.5707963 \r\n"
                      "100.300 \t 1.2 \t 2.0 \t 3.0 \r\n";

  explicit MrclamFixture(const std::string& name) : dir(scratch(name)) {}
  void write() const {
    write_file(dir / "Barcodes.dat", kHeader + "  1 \t   5 \r\n  2 \t  14 \r\n  6 \t  63 \r\n");
    write_file(dir / "Landmark_Groundtruth.dat",
               kHeader + "  6 \t 0.5 \t -4.25 \t 0.0003 \t 0.0004 \r\n");
    write_file(dir / "Robot1_Odometry.dat", odometry);
    write_file(dir / "Robot1_Measurement.dat", measurement);
    write_file(dir / "Robot1_Groundtruth.dat", truth);
  }
  [[nodiscard]] MrclamOptions options() const {
    MrclamOptions o;
    o.dataset_dir = dir;
    o.robot = 1;
    o.common.output = dir / "out.mcap";
    return o;
  }
};

TEST(MrclamImport, WritesOdometrySightingsTruthAndMap) {
  MrclamFixture f("mrclam-good");
  f.write();
  const ImportSummary summary = import_mrclam(f.options());
  EXPECT_EQ(summary.messages.at("odometry.odom"), 4u);
  EXPECT_EQ(summary.messages.at("sightings.landmarks"), 2u);
  EXPECT_EQ(summary.messages.at("truth.pose"), 3u);
  EXPECT_EQ(summary.skipped_total(), 1u);
  EXPECT_EQ(summary.skipped.begin()->first, "barcode 99 is not in Barcodes.dat");
  EXPECT_EQ(summary.start_time, 99'900'000'000LL);
  EXPECT_EQ(summary.end_time, 102'500'000'000LL);

  const auto odo = read_topic<Odometry>(f.options().common.output, "odometry.odom");
  ASSERT_EQ(odo.size(), 4u);
  EXPECT_EQ(odo[0].first, 100'000'000'000LL);
  EXPECT_NEAR(odo[1].second.pose.x, 0.5, 1e-12);
  EXPECT_NEAR(odo[2].second.pose.x, 1.5, 1e-12) << "command held over the gap";
  EXPECT_DOUBLE_EQ(odo[2].second.angular_velocity_radps, 0.5);
  EXPECT_NEAR(odo[3].second.pose.theta, 0.5, 1e-12);
  EXPECT_NEAR(odo[3].second.pose.x, 1.5, 1e-12);
  EXPECT_NEAR(odo[3].second.distance_m, 1.5, 1e-12);

  const auto sightings = read_topic<LandmarkObservations>(f.options().common.output, "sightings.landmarks");
  ASSERT_EQ(sightings.size(), 2u);
  EXPECT_EQ(sightings[0].first, 100'200'000'000LL);
  ASSERT_EQ(sightings[0].second.landmarks.size(), 2u);
  const auto& tube = sightings[0].second.landmarks[0];
  EXPECT_EQ(tube.landmark_class, "tube");
  EXPECT_EQ(tube.identity, 6);
  EXPECT_NEAR(tube.x_m, 2.0 * std::cos(0.1), 1e-12);
  EXPECT_NEAR(tube.y_m, 2.0 * std::sin(0.1), 1e-12);
  EXPECT_GT(tube.covariance[0], 0.0);
  EXPECT_EQ(sightings[0].second.landmarks[1].landmark_class, "robot");
  EXPECT_EQ(sightings[0].second.landmarks[1].identity, 2);
  EXPECT_EQ(sightings[1].second.landmarks.size(), 1u);

  const auto truth = read_topic<Pose3DWithCovariance>(f.options().common.output, "truth.pose");
  ASSERT_EQ(truth.size(), 3u);
  EXPECT_DOUBLE_EQ(truth[1].second.position[0], 1.1);
  EXPECT_NEAR(truth[1].second.orientation[0], std::cos(0.5 * 1.5707963), 1e-12);
  EXPECT_NEAR(truth[1].second.orientation[3], std::sin(0.5 * 1.5707963), 1e-12);
  EXPECT_EQ(truth[1].second.covariance, (std::array<double, 36>{}));

  auto mcap = mcap::IndexedReader::open(f.options().common.output);
  ASSERT_EQ(mcap.summary().attachments.size(), 1u);
  const auto attachment = mcap.read_attachment(mcap.summary().attachments[0]);
  EXPECT_EQ(attachment.name, "map.csv");
  const std::string csv(reinterpret_cast<const char*>(attachment.data.data()), attachment.data.size());
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "id,class,x,y,z,diameter,height,sigma_xy");
  EXPECT_NE(csv.find("6,tube,0.5,-4.25,0,0.1,0,"), std::string::npos) << csv;

  const Registry reg = registry();
  RecordingReader reader(f.options().common.output, reg);
  const auto meta = reader.metadata("vtb.import");
  EXPECT_EQ(meta.at("format"), "mrclam");
  EXPECT_EQ(meta.at("robot"), "1");
  EXPECT_NE(meta.at("source_files").find("Robot1_Measurement.dat"), std::string::npos);
  EXPECT_NE(meta.at("messages").find("\"truth.pose\":3"), std::string::npos) << meta.at("messages");
  // The sightings are in base_link already: no fixed frames.
  EXPECT_EQ(first_frame(f.options().common.output, "sightings.landmarks"), "base_link");
  EXPECT_EQ(first_frame(f.options().common.output, "truth.pose"), "map");
  EXPECT_EQ(reader.metadata("vtb.frames").count("links"), 1u);
  EXPECT_TRUE(reader.frames("replay").empty());
}

TEST(MrclamImport, OdometryCanStartAtTheTruePose) {
  MrclamFixture f("mrclam-truth-origin");
  f.write();
  MrclamOptions o = f.options();
  o.odometry_from_truth = true;
  (void)import_mrclam(o);
  const auto odo = read_topic<Odometry>(o.common.output, "odometry.odom");
  EXPECT_NEAR(odo[0].second.pose.x, 1.05, 1e-9);  // truth interpolated at 100.0 s
  EXPECT_NEAR(odo[0].second.pose.y, 2.0, 1e-9);
}

struct BadLine {
  const char* name;
  const char* file;     // which file gets the bad line
  const char* line;     // appended after the good lines
  int line_number;
  const char* needle;
};

class MrclamBadLine : public ::testing::TestWithParam<BadLine> {};

TEST_P(MrclamBadLine, NamesFileAndLineAndLeavesNoOutput) {
  const BadLine c = GetParam();
  MrclamFixture f(std::string("mrclam-bad-") + c.name);
  std::string* target = std::string(c.file) == "Robot1_Odometry.dat" ? &f.odometry
                        : std::string(c.file) == "Robot1_Measurement.dat" ? &f.measurement
                                                                           : &f.truth;
  *target += c.line;
  f.write();
  expect_input_error([&] { (void)import_mrclam(f.options()); },
                     {std::string(c.file) + ":" + std::to_string(c.line_number) + ":", c.needle});
  EXPECT_FALSE(fs::exists(f.options().common.output)) << "partial output removed";
}

INSTANTIATE_TEST_SUITE_P(
    Importers, MrclamBadLine,
    ::testing::Values(BadLine{"columns", "Robot1_Odometry.dat", "103.0 1.0\r\n", 9, "needs 3 columns, found 2"},
                      BadLine{"number", "Robot1_Odometry.dat", "103.0 1.0x 0.0\r\n", 9, "'1.0x' is not a finite number"},
                      BadLine{"backwards", "Robot1_Odometry.dat", "100.0 1.0 0.0\r\n", 9, "time goes backwards"},
                      BadLine{"time", "Robot1_Groundtruth.dat", "1e400 1 2 3\r\n", 8, "not a finite number"},
                      BadLine{"barcode", "Robot1_Measurement.dat", "101.0 6.5 2.0 0.0\r\n", 9, "not an integer"},
                      BadLine{"range", "Robot1_Measurement.dat", "101.0 63 -2.0 0.0\r\n", 9, "negative"},
                      // Issue #20: finite but absurd values that would overflow the dead reckoning.
                      BadLine{"huge_velocity", "Robot1_Odometry.dat", "103.0 1e308 0.0\r\n", 9,
                              "forward velocity: '1e308' m/s is not plausible"},
                      BadLine{"huge_turn_rate", "Robot1_Odometry.dat", "103.0 0.1 -1e300\r\n", 9,
                              "angular velocity: '-1e300' rad/s is not plausible"},
                      BadLine{"far_away", "Robot1_Odometry.dat", "103.0 100 0\r\n2000000.0 0 0\r\n", 10,
                              "dead-reckoned pose"},
                      BadLine{"huge_position", "Robot1_Groundtruth.dat", "100.4 1e300 2 3\r\n", 8, "not plausible"},
                      BadLine{"huge_range", "Robot1_Measurement.dat", "101.0 63 1e300 0.0\r\n", 9, "not plausible"},
                      BadLine{"huge_time", "Robot1_Odometry.dat", "9999999999.5 0 0\r\n", 9, "out of range"},
                      // Bytes that are not UTF-8 are quoted escaped (a raw \xff would garble a terminal).
                      BadLine{"bytes", "Robot1_Odometry.dat", "103.0 1.0\xff 0.0\r\n", 9, "'1.0\\xff' is not a finite"}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

TEST(MrclamImport, MissingFilesAndBadOptions) {
  MrclamFixture f("mrclam-missing");
  f.write();
  fs::remove(f.dir / "Robot1_Groundtruth.dat");
  expect_input_error([&] { (void)import_mrclam(f.options()); }, {"Robot1_Groundtruth.dat", "no such file"});
  EXPECT_FALSE(fs::exists(f.options().common.output));
  MrclamOptions o = f.options();
  o.robot = 6;
  expect_input_error([&] { (void)import_mrclam(o); }, {"--robot must be 1..5"});
}

// ---- CARMEN -----------------------------------------------------------------------------------------

const std::string kCarmen =
    "# CARMEN Logfile\n"
    "PARAM robot_front_laser_max 80.99 1.0 host 0.0\n"
    "ODOM 0.000000 0.000000 0.000000 0.000000 0.000000 0.000000 10.000000 host 0.0\n"
    "FLASER 4 1.00 81.91 2.50 0.00 0.0 0.0 0.0 0.0 0.0 0.0 10.050000 host 0.05\n"
    "ODOM 3.000000 4.000000 0.100000 0.500000 0.010000 0.000000 10.100000 host 0.1\n"
    "ODOM 3.000000 4.000000 0.100000 0.000000 0.000000 0.000000 10.090000 host 0.11\n"  // 10 ms back: kept
    "RLASER 1 1.0 0 0 0 0 0 0 10.2 host 0.2\n"
    "FLASER 3 1.00 2.00 3.00 0 0 0 0 0 0 10.300000 host 0.3\n";

TEST(CarmenImport, WritesScansAndOdometry) {
  const fs::path dir = scratch("carmen-good");
  write_file(dir / "log.clf", kCarmen);
  CarmenOptions o;
  o.log = dir / "log.clf";
  o.common.output = dir / "out.mcap";
  const ImportSummary summary = import_carmen(o);
  EXPECT_EQ(summary.messages.at("laser.scan"), 2u);
  EXPECT_EQ(summary.messages.at("odometry.odom"), 3u);
  EXPECT_EQ(summary.out_of_order, 1u);
  EXPECT_EQ(summary.skipped.at("RLASER messages are not imported"), 1u);
  EXPECT_EQ(summary.counters.at("laser beams without return (reading >= range_max or <= 0)"), 2u);

  const auto scans = read_topic<LaserScan>(o.common.output, "laser.scan");
  ASSERT_EQ(scans.size(), 2u);
  EXPECT_EQ(scans[0].first, 10'050'000'000LL);
  const LaserScan& s = scans[0].second;
  ASSERT_EQ(s.size(), 4u);
  ASSERT_TRUE(s.consistent());
  EXPECT_FLOAT_EQ(s.azimuth_rad[0], static_cast<float>(-std::numbers::pi / 2));
  EXPECT_FLOAT_EQ(s.azimuth_rad[1], static_cast<float>(-std::numbers::pi / 4));  // even count: fov / n
  EXPECT_FLOAT_EQ(s.range_m[0], 1.0F);
  EXPECT_FALSE(s.has_return(1)) << "max-range code";
  EXPECT_FLOAT_EQ(s.range_m[2], 2.5F);
  EXPECT_FALSE(s.has_return(3)) << "zero reading";
  EXPECT_FLOAT_EQ(s.range_max_m, 80.0F);
  EXPECT_EQ(s.hit_class[0], HitClass::kNone);
  EXPECT_FLOAT_EQ(s.elevation_rad[0], 0.0F);
  const LaserScan& odd = scans[1].second;
  EXPECT_FLOAT_EQ(odd.azimuth_rad[2], static_cast<float>(std::numbers::pi / 2));  // odd count: both ends

  const auto odo = read_topic<Odometry>(o.common.output, "odometry.odom");
  ASSERT_EQ(odo.size(), 3u);
  EXPECT_EQ(odo[1].first, 10'090'000'000LL) << "the reader sorts by log time";
  EXPECT_DOUBLE_EQ(odo[2].second.pose.x, 3.0);
  EXPECT_DOUBLE_EQ(odo[2].second.linear_velocity_mps, 0.5);
  EXPECT_DOUBLE_EQ(odo[2].second.angular_velocity_radps, 0.01);
  EXPECT_DOUBLE_EQ(odo[2].second.distance_m, 5.0);

  const Registry reg = registry();
  RecordingReader reader(o.common.output, reg);
  EXPECT_EQ(reader.metadata("carmen.params").at("robot_front_laser_max"), "80.99");
  EXPECT_EQ(reader.metadata("vtb.import").at("format"), "carmen");
  // Without the mount parameters the laser sits at base_link.
  EXPECT_EQ(first_frame(o.common.output, "laser.scan"), "laser");
  EXPECT_EQ(reader.frames("replay").lookup("base_link", "laser").matrix(), Isometry3::Identity().matrix());
}

TEST(CarmenImport, TheLaserSitsAtItsMountParameters) {
  const fs::path dir = scratch("carmen-mount");
  write_file(dir / "log.clf", "PARAM robot_frontlaser_offset 0.25 1.0 host 0.0\n"
                              "PARAM robot_frontlaser_angular_offset 0.1 1.0 host 0.0\n" + kCarmen);
  CarmenOptions o;
  o.log = dir / "log.clf";
  o.common.output = dir / "out.mcap";
  (void)import_carmen(o);
  const Isometry3 T = recorded_frames(o.common.output).lookup("base_link", "laser");
  EXPECT_EQ(T.translation(), Vec3(0.25, 0.0, 0.0));
  EXPECT_NEAR(std::atan2(T.linear()(1, 0), T.linear()(0, 0)), 0.1, 1e-15);
  write_file(dir / "bad.clf", "PARAM robot_frontlaser_offset ahead 1.0 host 0.0\n" + kCarmen);
  o.log = dir / "bad.clf";
  expect_input_error([&] { (void)import_carmen(o); }, {"bad.clf:1", "robot_frontlaser_offset"});
}

TEST(CarmenImport, ReadsBz2AndStopsAtMaxLines) {
  const fs::path dir = scratch("carmen-bz2");
  std::vector<char> compressed(kCarmen.size() + 1000);
  auto length = static_cast<unsigned>(compressed.size());
  ASSERT_EQ(BZ2_bzBuffToBuffCompress(compressed.data(), &length, const_cast<char*>(kCarmen.data()),
                                     static_cast<unsigned>(kCarmen.size()), 9, 0, 0),
            BZ_OK);
  write_file(dir / "log.clf.bz2", std::string(compressed.data(), length));
  CarmenOptions o;
  o.log = dir / "log.clf.bz2";
  o.common.output = dir / "out.mcap";
  o.common.max_lines = 3;
  const ImportSummary summary = import_carmen(o);
  EXPECT_EQ(summary.lines, 3u);
  EXPECT_EQ(summary.messages.at("laser.scan"), 1u);
  EXPECT_EQ(summary.messages.at("odometry.odom"), 1u);
}

struct CarmenBad {
  const char* name;
  const char* line;
  const char* needle;
};
class CarmenBadLine : public ::testing::TestWithParam<CarmenBad> {};

TEST_P(CarmenBadLine, NamesFileAndLine) {
  const CarmenBad c = GetParam();
  const fs::path dir = scratch(std::string("carmen-bad-") + c.name);
  write_file(dir / "bad.clf", kCarmen + c.line);
  CarmenOptions o;
  o.log = dir / "bad.clf";
  o.common.output = dir / "out.mcap";
  expect_input_error([&] { (void)import_carmen(o); }, {"bad.clf:9:", c.needle});
  EXPECT_FALSE(fs::exists(o.common.output));
}

INSTANTIATE_TEST_SUITE_P(
    Importers, CarmenBadLine,
    ::testing::Values(CarmenBad{"beams", "FLASER 3 1.0 2.0 0 0 0 0 0 0 11.0 host 0.0\n", "needs 14 columns, found 13"},
                      CarmenBad{"odom_columns", "ODOM 1 2 3 11.0 host 0.0\n", "needs 10 columns"},
                      CarmenBad{"number", "ODOM 1 2 nan 0 0 0 11.0 host 0.0\n", "'nan' is not a finite number"},
                      CarmenBad{"backwards", "ODOM 1 2 3 0 0 0 8.0 host 0.0\n", "time goes backwards by 2.1"},
                      CarmenBad{"count", "FLASER x 1 2\n", "num_readings: 'x' is not an integer"},
                      // Issue #20: bytes that are not UTF-8 where a message name is expected.
                      CarmenBad{"bytes", "caf\xe9 1 2 3\n", "'caf\\xe9' is not a CARMEN message name"},
                      CarmenBad{"control", "OD\x01OM 1 2 3\n", "'OD\\x01OM' is not a CARMEN message name"},
                      CarmenBad{"huge_tv", "ODOM 1 2 3 1e308 0 0 11.0 host 0.0\n", "tv: '1e308' m/s is not plausible"},
                      CarmenBad{"huge_x", "ODOM 1e200 2 3 0 0 0 11.0 host 0.0\n", "x: '1e200' m is not plausible"}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

// ---- Victoria Park ----------------------------------------------------------------------------------

struct VpFixture {
  fs::path dir;
  std::string odometry = "# cols: time_s speed_mps steering_rad\n10.000 2.0 0.1\n10.025 2.0 0.1\n";
  std::string gps = "# cols\n10.0 -67.5 -41.25\n";
  std::string laser_times = "# cols\n0 10.010\n1 10.213\n";
  std::string trees = "# cols\n0 10.010 10.0 1.5707963267948966 0.3\n0 10.010 5.0 0.0 0.2\n";
  explicit VpFixture(const std::string& name) : dir(scratch(name)) {}
  void write() const {
    write_file(dir / "vp_odometry.txt", odometry);
    write_file(dir / "vp_gps.txt", gps);
    write_file(dir / "vp_laser_times.txt", laser_times);
    write_file(dir / "vp_tree_detections.txt", trees);
  }
  [[nodiscard]] VictoriaParkOptions options() const {
    VictoriaParkOptions o;
    o.dataset_dir = dir;
    o.common.output = dir / "out.mcap";
    return o;
  }
};

TEST(VictoriaParkImport, WritesOdometryGpsAndTreesPerScan) {
  VpFixture f("vp-good");
  f.write();
  const ImportSummary summary = import_victoria_park(f.options());
  EXPECT_EQ(summary.messages.at("odometry.odom"), 2u);
  EXPECT_EQ(summary.messages.at("gps.fix"), 1u);
  EXPECT_EQ(summary.messages.at("trees.landmarks"), 2u) << "one per scan, empty ones included";
  EXPECT_EQ(summary.counters.at("tree detections"), 2u);

  const auto odo = read_topic<Odometry>(f.options().common.output, "odometry.odom");
  const double v = 2.0 / (1.0 - std::tan(0.1) * 0.76 / 2.83);
  EXPECT_NEAR(odo[0].second.linear_velocity_mps, v, 1e-12);
  EXPECT_NEAR(odo[0].second.angular_velocity_radps, v * std::tan(0.1) / 2.83, 1e-12);
  EXPECT_NEAR(odo[1].second.pose.theta, 0.025 * v * std::tan(0.1) / 2.83, 1e-12);
  EXPECT_NEAR(odo[1].second.distance_m, 0.025 * v, 1e-12);

  const auto gps = read_topic<GpsFix>(f.options().common.output, "gps.fix");
  EXPECT_EQ(gps[0].second.status, GpsFix::Status::kFix);
  EXPECT_DOUBLE_EQ(gps[0].second.position[0], -67.5);
  EXPECT_DOUBLE_EQ(gps[0].second.covariance[0], 4.0);

  const auto trees = read_topic<LandmarkObservations>(f.options().common.output, "trees.landmarks");
  ASSERT_EQ(trees.size(), 2u);
  EXPECT_EQ(trees[0].first, 10'010'000'000LL);
  ASSERT_EQ(trees[0].second.landmarks.size(), 2u);
  EXPECT_TRUE(trees[1].second.landmarks.empty());
  const auto& ahead = trees[0].second.landmarks[0];  // laser bearing pi/2 = straight ahead
  EXPECT_EQ(ahead.landmark_class, "tree");
  EXPECT_NEAR(ahead.x_m, 10.0 + 3.78, 1e-9);
  EXPECT_NEAR(ahead.y_m, 0.5, 1e-9);
  EXPECT_NEAR(ahead.bearing_rad, std::atan2(0.5, 13.78), 1e-9);
  EXPECT_DOUBLE_EQ(ahead.diameter_m, 0.3);
  const auto& right = trees[0].second.landmarks[1];  // laser bearing 0 = to the right
  EXPECT_NEAR(right.x_m, 3.78, 1e-9);
  EXPECT_NEAR(right.y_m, 0.5 - 5.0, 1e-9);

  EXPECT_EQ(first_frame(f.options().common.output, "trees.landmarks"), "base_link");
  VictoriaParkOptions laser = f.options();
  laser.trees_in_laser_frame = true;
  (void)import_victoria_park(laser);
  const auto in_laser = read_topic<LandmarkObservations>(laser.common.output, "trees.landmarks");
  EXPECT_NEAR(in_laser[0].second.landmarks[1].bearing_rad, -std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(in_laser[0].second.landmarks[1].range_m, 5.0, 1e-12);
  // The trees stay in the laser's frame when asked; it sits at its mount.
  EXPECT_EQ(first_frame(laser.common.output, "trees.landmarks"), "laser");
  EXPECT_EQ(recorded_frames(laser.common.output).lookup("base_link", "laser").translation(),
            Vec3(2.83 + 0.95, 0.5, 0.0));
}

struct VpBad {
  const char* name;
  int file;  // 0 odometry, 1 gps, 2 laser times, 3 trees
  const char* line;
  const char* file_and_line;
  const char* needle;
};
class VictoriaParkBadLine : public ::testing::TestWithParam<VpBad> {};

TEST_P(VictoriaParkBadLine, NamesFileAndLine) {
  const VpBad c = GetParam();
  VpFixture f(std::string("vp-bad-") + c.name);
  std::string* files[] = {&f.odometry, &f.gps, &f.laser_times, &f.trees};
  *files[c.file] += c.line;
  f.write();
  expect_input_error([&] { (void)import_victoria_park(f.options()); }, {c.file_and_line, c.needle});
  EXPECT_FALSE(fs::exists(f.options().common.output));
}

INSTANTIATE_TEST_SUITE_P(
    Importers, VictoriaParkBadLine,
    ::testing::Values(VpBad{"odometry", 0, "10.05 2.0\n", "vp_odometry.txt:4:", "needs 3 columns"},
                      VpBad{"backwards", 0, "8.0 2.0 0.0\n", "vp_odometry.txt:4:", "time goes backwards"},
                      VpBad{"gps", 1, "11.0 1.0 abc\n", "vp_gps.txt:3:", "'abc' is not a finite number"},
                      VpBad{"index", 2, "5 10.5\n", "vp_laser_times.txt:4:", "scan index 5 where 2 was expected"},
                      VpBad{"scan_time", 3, "1 10.5 3.0 1.0 0.2\n", "vp_tree_detections.txt:4:", "differs from scan 1"},
                      VpBad{"bearing", 3, "1 10.213 3.0 4.0 0.2\n", "vp_tree_detections.txt:4:", "outside the laser's 0..pi"},
                      VpBad{"unknown_scan", 3, "7 10.213 3.0 1.0 0.2\n", "vp_tree_detections.txt:4:", "scan index 7"},
                      VpBad{"huge_speed", 0, "10.05 1e308 0.0\n", "vp_odometry.txt:4:", "speed: '1e308' m/s is not plausible"},
                      VpBad{"huge_gps", 1, "11.0 1e300 0\n", "vp_gps.txt:3:", "not plausible"},
                      VpBad{"bytes", 1, "11.0 1.0 \xc3\x28\n", "vp_gps.txt:3:", "'\\xc3(' is not a finite number"}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

// ---- issue #20: never destroy an input, bytes are bytes, empty files -------------------------------

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// No "NAME.partial-PID" file is left in `dir`.
void expect_no_partial_files(const fs::path& dir) {
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_EQ(entry.path().filename().string().find(".partial-"), std::string::npos) << entry.path();
  }
}

TEST(ImportFiles, AnOutputThatIsAnInputIsRefusedAndTheInputKept) {
  const fs::path dir = scratch("output-is-input");
  write_file(dir / "c.clf", kCarmen);
  std::vector<char> compressed(kCarmen.size() + 1000);
  auto length = static_cast<unsigned>(compressed.size());
  ASSERT_EQ(BZ2_bzBuffToBuffCompress(compressed.data(), &length, const_cast<char*>(kCarmen.data()),
                                     static_cast<unsigned>(kCarmen.size()), 9, 0, 0),
            BZ_OK);
  const std::string bz2(compressed.data(), length);
  write_file(dir / "c.clf.bz2", bz2);
  fs::create_directories(dir / "sub");
  fs::create_symlink(dir / "c.clf", dir / "link.clf");
  fs::create_hard_link(dir / "c.clf", dir / "hard.clf");
  for (const fs::path& output : {dir / "c.clf", dir / "sub" / ".." / "c.clf", dir / "link.clf", dir / "hard.clf"}) {
    CarmenOptions o;
    o.log = dir / "c.clf";
    o.common.output = output;
    expect_input_error([&] { (void)import_carmen(o); }, {"refusing to write", "it is an input"});
    EXPECT_EQ(read_bytes(dir / "c.clf"), kCarmen) << output;
  }
  CarmenOptions o;
  o.log = dir / "c.clf.bz2";
  o.common.output = dir / "c.clf.bz2";
  expect_input_error([&] { (void)import_carmen(o); }, {"refusing to write", "it is an input"});
  EXPECT_EQ(read_bytes(dir / "c.clf.bz2"), bz2);
  expect_no_partial_files(dir);

  MrclamFixture m("output-is-input-mrclam");
  m.write();
  MrclamOptions mo = m.options();
  mo.common.output = m.dir / "Robot1_Odometry.dat";
  expect_input_error([&] { (void)import_mrclam(mo); }, {"refusing to write", "Robot1_Odometry.dat"});
  EXPECT_EQ(read_bytes(m.dir / "Robot1_Odometry.dat"), m.odometry);

  VpFixture v("output-is-input-vp");
  v.write();
  VictoriaParkOptions vo = v.options();
  vo.common.output = v.dir / "vp_tree_detections.txt";
  expect_input_error([&] { (void)import_victoria_park(vo); }, {"refusing to write", "vp_tree_detections.txt"});
  EXPECT_EQ(read_bytes(v.dir / "vp_tree_detections.txt"), v.trees);
}

TEST(ImportFiles, AFailedImportLeavesTheOutputAsItWas) {
  const fs::path dir = scratch("failed-import-keeps-output");
  write_file(dir / "bad.clf", kCarmen + "ODOM 1 2 nan 0 0 0 11.0 host 0.0\n");
  write_file(dir / "out.mcap", "an earlier recording");
  CarmenOptions o;
  o.log = dir / "bad.clf";
  o.common.output = dir / "out.mcap";
  EXPECT_THROW((void)import_carmen(o), InputError);
  EXPECT_EQ(read_bytes(dir / "out.mcap"), "an earlier recording") << "the failed import must not touch it";
  expect_no_partial_files(dir);
  // A good import replaces it.
  write_file(dir / "good.clf", kCarmen);
  o.log = dir / "good.clf";
  EXPECT_EQ(import_carmen(o).messages.at("laser.scan"), 2u);
  EXPECT_EQ(read_topic<LaserScan>(dir / "out.mcap", "laser.scan").size(), 2u);
  expect_no_partial_files(dir);
}

TEST(CarmenImport, BytesAreBytes) {
  const fs::path dir = scratch("carmen-bytes");
  // A PARAM value that is not UTF-8 is a counted skip; a line of blanks and CRs is blank; the
  // summary (JSON and text) holds only valid UTF-8.
  write_file(dir / "log.clf", kCarmen + "PARAM robot_name caf\xe9 host 0.0\n \r\r\n\t\r\n");
  CarmenOptions o;
  o.log = dir / "log.clf";
  o.common.output = dir / "out.mcap";
  const ImportSummary summary = import_carmen(o);
  EXPECT_EQ(summary.skipped.at("PARAM with bytes that are not UTF-8 (not kept)"), 1u);
  EXPECT_EQ(summary.messages.at("laser.scan"), 2u);
  EXPECT_TRUE(is_valid_utf8(summary.to_json().dump()));
  EXPECT_TRUE(is_valid_utf8(summary.report()));
  // Every error message is valid UTF-8, however bad the bytes.
  write_file(dir / "bad.clf", kCarmen + "FLASER 2 1.0 \xff\xfe 0 0 0 0 0 0 11.0 host 0.0\n");
  o.log = dir / "bad.clf";
  try {
    (void)import_carmen(o);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_TRUE(is_valid_utf8(e.what())) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.clf:9: error: range reading 2: '\\xff\\xfe'"), std::string::npos)
        << e.what();
  }
  // A name that is a valid one but unknown is a counted skip, as before.
  write_file(dir / "other.clf", kCarmen + "NMEA-GGA 1 2 3\n");
  o.log = dir / "other.clf";
  EXPECT_EQ(import_carmen(o).skipped.at("NMEA-GGA messages are not imported"), 1u);
}

TEST(CarmenImport, ALogWithoutScansOrOdometryIsAnError) {
  const fs::path dir = scratch("carmen-empty");
  write_file(dir / "empty.clf", "# CARMEN Logfile\n# nothing else\n");
  CarmenOptions o;
  o.log = dir / "empty.clf";
  o.common.output = dir / "out.mcap";
  expect_input_error([&] { (void)import_carmen(o); }, {"empty.clf", "no FLASER or ODOM lines"});
  EXPECT_FALSE(fs::exists(o.common.output));
  write_file(dir / "odom-only.clf", "ODOM 0 0 0 0 0 0 10.0 host 0.0\n");
  o.log = dir / "odom-only.clf";
  const ImportSummary summary = import_carmen(o);
  ASSERT_EQ(summary.warnings.size(), 1u);
  EXPECT_NE(summary.warnings[0].find("no FLASER lines"), std::string::npos) << summary.warnings[0];
  EXPECT_NE(summary.report().find("warning: "), std::string::npos);
}

TEST(MrclamImport, EmptyFilesAreErrorsOrWarnings) {
  for (const char* required : {"Robot1_Odometry.dat", "Robot1_Groundtruth.dat", "Landmark_Groundtruth.dat"}) {
    MrclamFixture f(std::string("mrclam-empty-") + required);
    f.write();
    write_file(f.dir / required, kHeader);
    expect_input_error([&] { (void)import_mrclam(f.options()); }, {required, "no "});
    EXPECT_FALSE(fs::exists(f.options().common.output)) << required;
  }
  MrclamFixture f("mrclam-empty-measurement");
  f.measurement = kHeader;
  f.write();
  const ImportSummary summary = import_mrclam(f.options());
  ASSERT_EQ(summary.warnings.size(), 1u);
  EXPECT_NE(summary.warnings[0].find("Robot1_Measurement.dat: no measurement lines"), std::string::npos)
      << summary.warnings[0];
}

TEST(VictoriaParkImport, EmptyFilesAreErrorsOrWarnings) {
  {
    VpFixture f("vp-empty-odometry");
    f.odometry = "# cols\n";
    f.write();
    expect_input_error([&] { (void)import_victoria_park(f.options()); }, {"vp_odometry.txt", "no odometry lines"});
  }
  VpFixture f("vp-empty-optional");
  f.gps = "";
  f.trees = "# cols\n";
  f.write();
  ImportSummary summary = import_victoria_park(f.options());
  ASSERT_EQ(summary.warnings.size(), 2u);
  EXPECT_NE(summary.warnings[0].find("vp_gps.txt: no GPS lines"), std::string::npos) << summary.warnings[0];
  EXPECT_NE(summary.warnings[1].find("vp_tree_detections.txt: no tree detections"), std::string::npos)
      << summary.warnings[1];
  f.laser_times = "";
  f.write();
  summary = import_victoria_park(f.options());
  ASSERT_EQ(summary.warnings.size(), 2u);
  EXPECT_NE(summary.warnings[1].find("vp_laser_times.txt: no laser scan times"), std::string::npos)
      << summary.warnings[1];
}

TEST(ImportLines, PureParsersOnStrings) {
  const SourceLocation where{"f.txt", 3, 0};
  detail::CarmenLine line;
  detail::parse_carmen_line("ODOM 1 2 0.5 0.25 0.1 0 12.5 host 0", where, line);
  EXPECT_EQ(line.kind, detail::CarmenLine::Kind::kOdometry);
  EXPECT_DOUBLE_EQ(line.pose.y, 2.0);
  EXPECT_EQ(line.time, 12'500'000'000LL);
  detail::parse_carmen_line("FLASER 2 1.5 81.9 0 0 0 0 0 0 13 host 0", where, line);
  EXPECT_EQ(line.kind, detail::CarmenLine::Kind::kLaser);
  EXPECT_EQ(line.ranges_m, (std::vector<double>{1.5, 81.9}));
  EXPECT_THROW(detail::parse_carmen_line(" \r ", where, line), InputError);
  EXPECT_TRUE(detail::is_blank_or_comment(" \r\t"));
  EXPECT_TRUE(detail::is_blank_or_comment(" \r# x"));
  EXPECT_FALSE(detail::is_blank_or_comment(" \rx"));
  EXPECT_EQ(detail::parse_mrclam_odometry_line("1.5 0.25 -0.5", where).w_radps, -0.5);
  EXPECT_EQ(detail::parse_vp_tree_line("3 1.5 2.0 1.0 0.25", where).index, 3);
  // 10-digit times above the int64 ns range do not overflow.
  EXPECT_THROW((void)detail::parse_time_ns("9999999999", where, "t"), InputError);
  EXPECT_EQ(detail::parse_time_ns("9199999999.5", where, "t"), 9'199'999'999'500'000'000LL);
}

}  // namespace
