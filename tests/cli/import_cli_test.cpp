// `vtb import` as a user runs it (issue #20): an output that is an input is refused with status 2
// and the input kept; bad bytes and absurd numbers are file:line errors (status 2); empty files
// are errors or warnings.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <initializer_list>
#include <string>
#include <string_view>

#include "../support/run_vtb.hpp"

namespace {

namespace fs = std::filesystem;
using vtb::test::scratch;
using vtb::test::vtb;

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

bool contains(const std::string& text, const std::string& needle) { return text.find(needle) != std::string::npos; }

/// The pieces one after the other (appended: `"lit" + std::string` trips GCC 12's -Wrestrict).
std::string cat(std::initializer_list<std::string_view> pieces) {
  std::string out;
  for (const auto piece : pieces) out.append(piece);
  return out;
}

/// A path quoted for the shell.
std::string q(const fs::path& p) { return cat({"'", p.string(), "'"}); }

const std::string kCarmen =
    "# CARMEN Logfile\n"
    "ODOM 0.0 0.0 0.0 0.0 0.0 0.0 10.0 host 0.0\n"
    "FLASER 3 1.00 2.00 3.00 0 0 0 0 0 0 10.3 host 0.3\n"
    "ODOM 1.0 0.0 0.0 0.5 0.0 0.0 10.5 host 0.5\n";

void write_mrclam(const fs::path& dir, const std::string& odometry = "100.0 0.1 0.0\n100.5 0.1 0.0\n") {
  fs::create_directories(dir);
  write_file(dir / "Barcodes.dat", "# header\n1 5\n6 63\n");
  write_file(dir / "Landmark_Groundtruth.dat", "6 0.5 -4.25 0.0003 0.0004\n");
  write_file(dir / "Robot1_Odometry.dat", odometry);
  write_file(dir / "Robot1_Measurement.dat", "100.2 63 2.0 0.1\n");
  write_file(dir / "Robot1_Groundtruth.dat", "99.9 1.0 2.0 0.0\n100.6 1.1 2.0 0.1\n");
}

void write_victoria_park(const fs::path& dir, const std::string& gps = "10.0 -67.5 -41.25\n") {
  fs::create_directories(dir);
  write_file(dir / "vp_odometry.txt", "10.000 2.0 0.1\n10.025 2.0 0.1\n");
  write_file(dir / "vp_gps.txt", gps);
  write_file(dir / "vp_laser_times.txt", "0 10.010\n");
  write_file(dir / "vp_tree_detections.txt", "0 10.010 10.0 1.5 0.3\n");
}

TEST(ImportCli, AnOutputThatIsAnInputIsRefusedWithStatus2AndTheInputKept) {
  const fs::path dir = scratch("import-cli-output-is-input", true);
  const fs::path log = dir / "c.clf";
  write_file(log, kCarmen);
  ASSERT_EQ(vtb::test::run_shell(cat({"cp ", q(log), " ", q(dir / "d.clf"), " && bzip2 ", q(dir / "d.clf")})).status, 0);
  const std::string bz2 = read_bytes(dir / "d.clf.bz2");
  fs::create_symlink(log, dir / "link.mcap");
  fs::create_directories(dir / "sub");

  for (const fs::path& output : {log, dir / "link.mcap", dir / "sub" / ".." / "c.clf"}) {
    const auto r = vtb(cat({"import carmen ", q(log), " -o ", q(output), " -q"}));
    EXPECT_EQ(r.status, 2) << output << "\n" << r.output;
    EXPECT_TRUE(contains(r.output, "it is an input")) << r.output;
    EXPECT_EQ(read_bytes(log), kCarmen) << "the input must survive: " << output;
  }
  {
    const auto r = vtb(cat({"import carmen ", q(dir / "d.clf.bz2"), " -o ", q(dir / "d.clf.bz2"), " -q"}));
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_EQ(read_bytes(dir / "d.clf.bz2"), bz2);
  }
  {
    write_mrclam(dir / "mrclam");
    const std::string odometry = read_bytes(dir / "mrclam" / "Robot1_Odometry.dat");
    const auto r = vtb(cat({"import mrclam ", q(dir / "mrclam"), " -o ", q(dir / "mrclam" / "Robot1_Odometry.dat"), " -q"}));
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_EQ(read_bytes(dir / "mrclam" / "Robot1_Odometry.dat"), odometry);
  }
  {
    write_victoria_park(dir / "vp");
    const std::string gps = read_bytes(dir / "vp" / "vp_gps.txt");
    const auto r = vtb(cat({"import victoria-park ", q(dir / "vp"), " -o ", q(dir / "vp" / "vp_gps.txt"), " -q"}));
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_EQ(read_bytes(dir / "vp" / "vp_gps.txt"), gps);
  }
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    EXPECT_FALSE(contains(entry.path().filename().string(), ".partial-")) << entry.path();
  }
  // The same commands with another output work.
  EXPECT_EQ(vtb(cat({"import carmen ", q(dir / "d.clf.bz2"), " -o ", q(dir / "out.mcap"), " -q"})).status, 0);
}

TEST(ImportCli, BadBytesAndAbsurdNumbersAreFileLineErrors) {
  const fs::path dir = scratch("import-cli-bad-lines", true);
  write_file(dir / "small.clf", cat({kCarmen, "caf\xe9 1 2 3\n"}));
  write_file(dir / "out.mcap", "kept");
  auto r = vtb(cat({"import carmen ", q(dir / "small.clf"), " -o ", q(dir / "out.mcap"), " -q"}));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "small.clf:5: error: 'caf\\xe9' is not a CARMEN message name")) << r.output;
  EXPECT_EQ(read_bytes(dir / "out.mcap"), "kept") << "a failed import leaves the output as it was";

  write_mrclam(dir / "mrclam", "100.0 0.1 0.0\n100.5 1e308 0.0\n101.0 0.1 0.0\n");
  r = vtb(cat({"import mrclam ", q(dir / "mrclam"), " -o ", q(dir / "mrclam.mcap"), " -q"}));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "Robot1_Odometry.dat:2: error: forward velocity: '1e308' m/s is not plausible")) << r.output;
  EXPECT_FALSE(fs::exists(dir / "mrclam.mcap"));
}

TEST(ImportCli, EmptyFilesAreErrorsOrWarnings) {
  const fs::path dir = scratch("import-cli-empty", true);
  write_mrclam(dir / "mrclam", "# only a comment\n");
  auto r = vtb(cat({"import mrclam ", q(dir / "mrclam"), " -o ", q(dir / "m.mcap"), " -q"}));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "Robot1_Odometry.dat: no odometry lines")) << r.output;

  write_victoria_park(dir / "vp", "");
  r = vtb(cat({"import victoria-park ", q(dir / "vp"), " -o ", q(dir / "vp.mcap"), " -q"}));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "import: warning: ")) << r.output;
  EXPECT_TRUE(contains(r.output, "vp_gps.txt: no GPS lines")) << r.output;
}

}  // namespace
