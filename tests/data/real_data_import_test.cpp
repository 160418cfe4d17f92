// Real data end to end: `vtb import` of MRCLAM robot 1, CARMEN intel and Victoria Park, read back
// with RecordingReader and checked against the data files' own line counts; `vtb fit-noise` on the
// CARMEN import. Skipped when the data is not there (VTB_DATA_DIR, else ../shared/data beside the
// source tree).

#include <bzlib.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include "vtb/board/registry.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/record/recording.hpp"
#include "vtb/sensors/types.hpp"

namespace {

namespace fs = std::filesystem;

struct Result {
  int status = -1;
  std::string output;
};

Result run(const std::string& args, bool with_stderr = true) {
  const std::string command = std::string(VTB_EXECUTABLE) + " " + args + (with_stderr ? " 2>&1" : " 2>/dev/null");
  Result r;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe) != nullptr) r.output += buffer.data();
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

fs::path data_dir() {
  if (const char* env = std::getenv("VTB_DATA_DIR"); env != nullptr && *env != '\0') return env;
  return fs::path(VTB_SOURCE_DIR).parent_path() / "shared" / "data";
}

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(VTB_BINARY_DIR) / "test-output" / "real-data" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<std::string> data_lines(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    lines.push_back(line);
  }
  return lines;
}

std::string bunzip(const fs::path& path) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return {};
  int error = 0;
  BZFILE* bz = BZ2_bzReadOpen(&error, f, 0, 0, nullptr, 0);
  std::string text;
  std::array<char, 1 << 16> buffer{};
  while (error == BZ_OK) {
    const int n = BZ2_bzRead(&error, bz, buffer.data(), static_cast<int>(buffer.size()));
    if (n > 0) text.append(buffer.data(), static_cast<std::size_t>(n));
  }
  BZ2_bzReadClose(&error, bz);
  std::fclose(f);
  return text;
}

vtb::Registry registry() {
  vtb::Registry r;
  vtb::register_board_types(r);
  vtb::register_sensor_types(r);
  r.add_payload<vtb::LandmarkObservations>();
  return r;
}

/// Messages per topic as RecordingReader decodes them, plus landmark totals per topic.
struct ReadBack {
  std::map<std::string, std::uint64_t> messages;
  std::map<std::string, std::uint64_t> landmarks;
  std::map<std::string, std::uint64_t> index_counts;
  std::map<std::string, std::string> import_meta;
  bool time_ordered = true;
};

ReadBack read_back(const fs::path& path) {
  const vtb::Registry reg = registry();
  vtb::record::RecordingReader reader(path, reg);
  ReadBack rb;
  for (const auto& t : reader.topics()) rb.index_counts[t.topic] = t.message_count;
  rb.import_meta = reader.metadata("vtb.import");
  auto cursor = reader.samples();
  vtb::TimeNs last = 0;
  while (auto s = cursor.next()) {
    const std::string& topic = reader.topics()[s->topic].topic;
    ++rb.messages[topic];
    if (s->sample.stamp < last) rb.time_ordered = false;
    last = s->sample.stamp;
    if (s->sample.type->name == "vtb.LandmarkObservations") {
      rb.landmarks[topic] += static_cast<const vtb::LandmarkObservations*>(s->sample.payload.get())->landmarks.size();
    }
  }
  return rb;
}

#define REQUIRE_DATA(path)                                                                           \
  do {                                                                                               \
    if (!fs::exists(path)) GTEST_SKIP() << "real data not found: " << (path) << " (set VTB_DATA_DIR)"; \
  } while (false)

TEST(RealDataImport, MrclamRobot1) {
  const fs::path dir = data_dir() / "mrclam" / "MRCLAM_Dataset6";
  REQUIRE_DATA(dir / "Robot1_Odometry.dat");
  const fs::path out = scratch("mrclam") / "r1.mcap";
  const Result r = run("import mrclam " + dir.string() + " --robot 1 -o " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("import: "), std::string::npos) << "progress lines on stderr";

  // Expected counts from the files themselves.
  std::set<int> known;
  for (const auto& line : data_lines(dir / "Barcodes.dat")) {
    std::istringstream in(line);
    int subject = 0;
    int barcode = 0;
    in >> subject >> barcode;
    known.insert(barcode);
  }
  std::uint64_t sightings = 0;
  std::uint64_t groups = 0;
  std::string last_time;
  for (const auto& line : data_lines(dir / "Robot1_Measurement.dat")) {
    std::istringstream in(line);
    std::string time;
    int barcode = 0;
    in >> time >> barcode;
    if (known.count(barcode) == 0) continue;
    ++sightings;
    if (time != last_time) ++groups;
    last_time = time;
  }
  const ReadBack rb = read_back(out);
  EXPECT_TRUE(rb.time_ordered);
  EXPECT_EQ(rb.messages.at("odometry.odom"), data_lines(dir / "Robot1_Odometry.dat").size());
  EXPECT_EQ(rb.messages.at("truth.pose"), data_lines(dir / "Robot1_Groundtruth.dat").size());
  EXPECT_EQ(rb.messages.at("sightings.landmarks"), groups);
  EXPECT_EQ(rb.landmarks.at("sightings.landmarks"), sightings);
  EXPECT_EQ(rb.index_counts, rb.messages);
  EXPECT_EQ(rb.import_meta.at("format"), "mrclam");
  EXPECT_EQ(rb.import_meta.at("robot"), "1");
}

TEST(RealDataImport, CarmenIntelAndFitNoise) {
  const fs::path log = data_dir() / "carmen" / "intel.clf.bz2";
  REQUIRE_DATA(log);
  const fs::path out = scratch("carmen") / "intel.mcap";
  const Result r = run("import carmen " + log.string() + " -o " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;

  std::uint64_t flaser = 0;
  std::uint64_t odom = 0;
  std::istringstream text(bunzip(log));
  std::string line;
  while (std::getline(text, line)) {
    if (line.rfind("FLASER ", 0) == 0) ++flaser;
    if (line.rfind("ODOM ", 0) == 0) ++odom;
  }
  ASSERT_GT(flaser, 0u);
  const ReadBack rb = read_back(out);
  EXPECT_TRUE(rb.time_ordered) << "the reader returns out-of-order lines in log-time order";
  EXPECT_EQ(rb.messages.at("laser.scan"), flaser);
  EXPECT_EQ(rb.messages.at("odometry.odom"), odom);
  EXPECT_EQ(rb.index_counts, rb.messages);

  const Result fit = run("fit-noise " + out.string() + " --json", false);
  ASSERT_EQ(fit.status, 0) << fit.output;
  const auto j = nlohmann::json::parse(fit.output);
  EXPECT_GE(j["stretches_used"].get<int>(), 3);
  EXPECT_GE(j["scans_used"].get<int>(), 50);
  // A SICK LMS on indoor surfaces: a few millimetres (the 1 cm steps of the log included ~3 mm).
  const double sigma = j["range_noise"]["sigma_trimmed_m"].get<double>();
  const double sigma_mad = j["range_noise"]["sigma_mad_m"].get<double>();
  EXPECT_GT(sigma, 0.002);
  EXPECT_LT(sigma, 0.02);
  EXPECT_GT(sigma_mad, 0.002);
  EXPECT_LT(sigma_mad, 0.02);
  EXPECT_NEAR(j["resolution_m"].get<double>(), 0.01, 1e-4);
  EXPECT_LT(j["dropout_rate"].get<double>(), 0.05);
  EXPECT_FALSE(j["bias"]["identifiable"].get<bool>());
}

TEST(RealDataImport, CarmenMaxLines) {
  const fs::path log = data_dir() / "carmen" / "fr079.clf.bz2";
  REQUIRE_DATA(log);
  const fs::path out = scratch("carmen-part") / "fr079-part.mcap";
  const Result r = run("import carmen " + log.string() + " --max-lines 1000 --quiet --json -o " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["lines"].get<int>(), 1000);
  const ReadBack rb = read_back(out);
  EXPECT_EQ(rb.messages.at("laser.scan") + rb.messages.at("odometry.odom") + j["skipped"].value("PARAM (kept in the metadata record carmen.params)", std::uint64_t{0}),
            1000u);
}

TEST(RealDataImport, VictoriaPark) {
  const fs::path dir = data_dir() / "victoria_park";
  REQUIRE_DATA(dir / "vp_tree_detections.txt");
  const fs::path out = scratch("victoria-park") / "vp.mcap";
  const Result r = run("import victoria-park " + dir.string() + " -o " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const ReadBack rb = read_back(out);
  EXPECT_TRUE(rb.time_ordered);
  EXPECT_EQ(rb.messages.at("odometry.odom"), data_lines(dir / "vp_odometry.txt").size());
  EXPECT_EQ(rb.messages.at("gps.fix"), data_lines(dir / "vp_gps.txt").size());
  EXPECT_EQ(rb.messages.at("trees.landmarks"), data_lines(dir / "vp_laser_times.txt").size());
  EXPECT_EQ(rb.landmarks.at("trees.landmarks"), data_lines(dir / "vp_tree_detections.txt").size());
  EXPECT_EQ(rb.index_counts, rb.messages);
  EXPECT_EQ(rb.import_meta.at("format"), "victoria-park");
}

TEST(RealDataImport, MissingDataSetIsBadInput) {
  const Result r = run("import mrclam /nonexistent/MRCLAM_Dataset6 -o " + (scratch("missing") / "x.mcap").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/MRCLAM_Dataset6/Barcodes.dat"), std::string::npos) << r.output;
}

}  // namespace
