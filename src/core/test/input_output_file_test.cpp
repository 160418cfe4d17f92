#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "vtb/core/error.hpp"
#include "vtb/core/input_file.hpp"
#include "vtb/core/output_path.hpp"

namespace vtb {
namespace {

namespace fs = std::filesystem;

class FileRules : public ::testing::Test {
 protected:
  void SetUp() override {
    clear_noted_input_files();
    dir_ = fs::temp_directory_path() / ("vtb_file_rules_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    clear_noted_input_files();
    fs::remove_all(dir_);
  }
  fs::path write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  static std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
  }
  fs::path dir_;
};

TEST_F(FileRules, ReadsARegularFileAndNotesIt) {
  const auto p = write("s.yaml", "seed: 1\n");
  EXPECT_EQ(read_input_file(p, "scenario file"), "seed: 1\n");
  ASSERT_EQ(noted_input_files().size(), 1U);
  EXPECT_TRUE(find_noted_input(p).has_value());
}

TEST_F(FileRules, RefusesDevicesDirectoriesAndHugeFiles) {
  EXPECT_THROW((void)read_input_file("/dev/zero", "scenario file"), InputError);  // used to read forever
  EXPECT_THROW((void)read_input_file(dir_, "scenario file"), InputError);
  EXPECT_THROW((void)read_input_file(dir_ / "missing.yaml", "scenario file"), InputError);
  const auto big = write("big.yaml", std::string(2000, '#'));
  try {
    (void)read_input_file(big, "scenario file", 1000);
    FAIL() << "a file above the limit was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("2000 bytes, more than the 1000 bytes"), std::string::npos) << e.what();
  }
}

TEST_F(FileRules, RefusesAnOutputThatIsAnInputThroughSymlinksDotDotAndHardLinks) {
  const auto in = write("c.clf", "ODOM 0 0 0\n");
  note_input_file(in);
  fs::create_directories(dir_ / "sub");
  fs::create_symlink(in, dir_ / "link.clf");
  fs::create_hard_link(in, dir_ / "hard.clf");
  for (const fs::path& out : {in, dir_ / "sub" / ".." / "c.clf", dir_ / "link.clf", dir_ / "hard.clf"}) {
    EXPECT_THROW(check_output_file(out, "recording"), InputError) << out;
    EXPECT_THROW(OutputFile(out, "recording"), InputError) << out;
  }
  EXPECT_EQ(slurp(in), "ODOM 0 0 0\n");
  EXPECT_NO_THROW(check_output_file(dir_ / "other.mcap", "recording"));
}

TEST_F(FileRules, OutputFileReplacesTheDestinationOnlyOnCommit) {
  const auto dest = write("summary.json", "old");
  {
    OutputFile out(dest, "summary");
    std::ofstream(out.temp_path()) << "new";
    EXPECT_EQ(slurp(dest), "old");
    EXPECT_EQ(out.temp_path().parent_path(), dest.parent_path());
    // Destroyed without commit (a failure): the old file stays, the temporary one goes.
  }
  EXPECT_EQ(slurp(dest), "old");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator{}), 1);
  {
    OutputFile out(dest, "summary");
    std::ofstream(out.temp_path()) << "new";
    out.commit();
  }
  EXPECT_EQ(slurp(dest), "new");
  write_output_file(dir_ / "deep" / "er" / "x.txt", "made");
  EXPECT_EQ(slurp(dir_ / "deep" / "er" / "x.txt"), "made");
}

TEST_F(FileRules, CommitRefusesAnInputReadAfterTheOutputWasOpened) {
  const auto dest = write("r.mcap", "recording");
  OutputFile out(dest, "recording");
  std::ofstream(out.temp_path()) << "other";
  note_input_file(dest);  // e.g. the command read it after choosing its output
  EXPECT_THROW(out.commit(), InputError);
  EXPECT_EQ(slurp(dest), "recording");
}

TEST_F(FileRules, KeepPartialLeavesTheTemporaryFile) {
  fs::path kept;
  {
    OutputFile out(dir_ / "r.mcap", "recording");
    std::ofstream(out.temp_path()) << "partial";
    kept = out.keep_partial();
  }
  EXPECT_EQ(slurp(kept), "partial");
  EXPECT_FALSE(fs::exists(dir_ / "r.mcap"));
}

}  // namespace
}  // namespace vtb
