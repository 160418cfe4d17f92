// One exit-status rule for every `vtb` command (README "Exit status"): damaged or invalid input
// is 2 (InputError), a failure of the run itself is 1 (RuntimeError), success is 0. Each command
// is run end to end on a damaged recording or an invalid file; `vtb log info` and `vtb log
// recover` also say what the damage is.

#include <gtest/gtest.h>

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../support/run_vtb.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using vtb::test::Result;
using vtb::test::scratch;
using vtb::test::vtb;

/// stderr alone, or stdout alone, of `vtb args` (run_shell merges them otherwise).
Result vtb_stderr(const std::string& args) {
  return vtb::test::run_shell("( " + std::string(VTB_EXECUTABLE) + " " + args + " 2>&1 >/dev/null )");
}
Result vtb_stdout(const std::string& args) {
  return vtb::test::run_shell("( " + std::string(VTB_EXECUTABLE) + " " + args + " 2>/dev/null )");
}

std::string source(const std::string& relative) { return std::string(VTB_SOURCE_DIR) + "/" + relative; }

std::string read_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& file, const std::string& bytes) {
  std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
}

/// Offsets and whole lengths of the top-level Chunk records of an MCAP file (a minimal walk).
std::vector<std::pair<std::size_t, std::size_t>> chunks_of(const std::string& mcap) {
  std::vector<std::pair<std::size_t, std::size_t>> chunks;
  std::size_t pos = 8;  // after the magic
  while (pos + 9 <= mcap.size()) {
    std::uint64_t length = 0;
    for (int i = 0; i < 8; ++i) length |= std::uint64_t{static_cast<unsigned char>(mcap[pos + 1 + i])} << (8 * i);
    if (mcap[pos] == 0x06) chunks.emplace_back(pos, 9 + length);
    if (mcap[pos] == 0x0F) break;  // DataEnd
    pos += 9 + length;
  }
  return chunks;
}

/// A recording of tests/fixtures/record-demo.yaml (4 s, chunks of 0.5 s) and damaged copies.
class DamagedInputs : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = scratch("exit-status", true);
    std::string scenario = read_bytes(source("tests/fixtures/record-demo.yaml"));
    for (auto at = scenario.find("@COMPRESSION@"); at != std::string::npos; at = scenario.find("@COMPRESSION@")) {
      scenario.replace(at, 13, "zstd");
    }
    write_bytes(dir_ / "record.yaml", scenario);
    const Result run = vtb("run " + (dir_ / "record.yaml").string() + " -q --out " + (dir_ / "run").string() +
                           " --record " + (dir_ / "good.mcap").string());
    ASSERT_EQ(run.status, 0) << run.output;
    const std::string good = read_bytes(dir_ / "good.mcap");
    const json info = json::parse(vtb("log info --json " + (dir_ / "good.mcap").string()).output);
    ASSERT_GT(info["chunk_count"].get<int>(), 4) << info.dump();
    messages_ = info["message_count"].get<std::uint64_t>();

    // A chunk with a flipped bit (the index intact): the damage shows when the chunk is read.
    const auto chunks = chunks_of(good);
    ASSERT_GT(chunks.size(), 4U);
    std::string corrupt = good;
    const std::size_t flip = chunks[2].first + chunks[2].second - 5;  // inside its compressed records
    corrupt[flip] = static_cast<char>(corrupt[flip] ^ 0x10);
    write_bytes(dir_ / "corrupt.mcap", corrupt);
    // 4 kB zeroed from the middle of the 4th chunk on, and a flipped bit in the summary section
    // (its CRC fails).
    std::string zeroed = good;
    std::fill_n(zeroed.begin() + static_cast<std::ptrdiff_t>(chunks[3].first + chunks[3].second / 2), 4096, '\0');
    zeroed[zeroed.size() - 200] = static_cast<char>(zeroed[zeroed.size() - 200] ^ 0x01);
    write_bytes(dir_ / "zeroed.mcap", zeroed);
    // Nothing left after the Header: no message can be recovered.
    std::string empty = good.substr(0, 200);
    empty.resize(good.size(), '\0');
    write_bytes(dir_ / "nothing.mcap", empty);
    write_bytes(dir_ / "garbage.mcap", "this is not an MCAP file at all\n");
    write_bytes(dir_ / "garbage.yaml", std::string("seed: [1, 2\n\x01\x02\x03 duration: {\n"));
    write_bytes(dir_ / "garbage.clf", "not a folder of MRCLAM files\n");
    fs::create_directories(dir_ / "bad-run");
    write_bytes(dir_ / "bad-run" / "summary.json", "{ not json");
  }

  static fs::path file(const std::string& name) { return dir_ / name; }

  static fs::path dir_;
  static std::uint64_t messages_;
};

fs::path DamagedInputs::dir_;
std::uint64_t DamagedInputs::messages_ = 0;

TEST_F(DamagedInputs, EveryCommandExitsWith2OnDamagedOrInvalidInput) {
  const std::string replay_chain = source("tests/fixtures/replay-chain.yaml");
  const std::string out = scratch("exit-status-out").string();
  const std::vector<std::pair<std::string, std::string>> commands = {
      {"run", "run " + file("garbage.yaml").string() + " -q --out " + out + "/run"},
      {"validate", "validate " + file("garbage.yaml").string()},
      {"replay (corrupt chunk)", "replay " + file("corrupt.mcap").string() + " --scenario " + replay_chain + " -q --out " +
                                     out + "/replay-corrupt"},
      {"replay (not MCAP)", "replay " + file("garbage.mcap").string() + " --scenario " + replay_chain + " -q --out " + out +
                                "/replay-garbage"},
      {"log info", "log info " + file("garbage.mcap").string()},
      {"log cat (corrupt chunk)", "log cat " + file("corrupt.mcap").string()},
      {"log cat (zeroed block)", "log cat " + file("zeroed.mcap").string()},
      {"log recover (nothing left)", "log recover " + file("nothing.mcap").string() + " " + out + "/recovered.mcap"},
      {"log recover (not MCAP)", "log recover " + file("garbage.mcap").string() + " " + out + "/recovered.mcap"},
      {"import carmen (a folder)", "import carmen " + dir_.string() + " -o " + out + "/carmen.mcap"},
      {"import mrclam (a file)", "import mrclam " + file("garbage.clf").string() + " -o " + out + "/mrclam.mcap"},
      {"map from-world", "map from-world " + file("garbage.yaml").string() + " -o " + out + "/map.csv"},
      {"world export", "world export " + file("garbage.yaml").string() + " -o " + out + "/world.csv"},
      {"plot-scan", "plot-scan " + file("bad-run").string() + " -o " + out + "/scan.png"},
      {"sweep", "sweep " + file("garbage.yaml").string() + " -q --out " + out + "/sweep"},
      {"fit-noise", "fit-noise " + file("corrupt.mcap").string()},
  };
  for (const auto& [name, args] : commands) {
    const Result r = vtb(args);
    EXPECT_EQ(r.status, 2) << name << ": vtb " << args << "\n" << r.output;
    EXPECT_NE(r.output.find("error"), std::string::npos) << name << ": a message says what is wrong\n" << r.output;
  }
  EXPECT_FALSE(fs::exists(out + "/recovered.mcap")) << "a recovery that kept nothing writes nothing";
}

TEST_F(DamagedInputs, AFailureOfTheRunItselfExitsWith1) {
  // The sweep file is valid; its one run fails in its worker (a parameter out of range there),
  // which is a failure of the sweep's runs, not bad input to `vtb sweep`.
  const fs::path sweep = file("failing-sweep.yaml");
  write_bytes(sweep, "scenario: " + source("tests/fixtures/sweep-pacing.yaml") +
                         "\nseeds: [1]\nrank: {metric: count.count, goal: max}\nparameters:\n  list:\n"
                         "    - {stop.threshold: 1.0, source.rate_hz: -1}\n");
  const Result r = vtb("sweep " + sweep.string() + " -q --out " + scratch("exit-status-sweep").string());
  EXPECT_EQ(r.status, 1) << r.output;
}

TEST_F(DamagedInputs, LogInfoClassifiesTheDamageOnStderr) {
  // The index is intact: nothing to warn about without reading every chunk.
  Result r = vtb_stderr("log info " + file("corrupt.mcap").string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output, "");
  // Zeroed block + bad summary CRC: the summary is damaged, the data corrupt, the file not truncated.
  r = vtb_stderr("log info " + file("zeroed.mcap").string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("warning: the summary section is damaged"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("CRC mismatch"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("warning: the file is corrupt"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("at byte offset"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("truncated"), std::string::npos) << "damage is not truncation\n" << r.output;
  const json j = json::parse(vtb_stdout("log info --json " + file("zeroed.mcap").string()).output);
  EXPECT_FALSE(j["truncated"].get<bool>());
  EXPECT_TRUE(j["corrupt"].get<bool>());
  EXPECT_FALSE(j["index_problem"].get<std::string>().empty());
  EXPECT_LT(j["message_count"].get<std::uint64_t>(), messages_);
  EXPECT_GT(j["message_count"].get<std::uint64_t>(), messages_ / 2);

  // Cut short: truncated, not corrupt.
  const std::string good = read_bytes(file("good.mcap"));
  write_bytes(file("cut.mcap"), good.substr(0, good.size() / 2));
  r = vtb_stderr("log info " + file("cut.mcap").string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("warning: the file is truncated"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("corrupt"), std::string::npos) << r.output;
}

TEST_F(DamagedInputs, LogRecoverReportsWhatItSkippedAndKeepsTheRest) {
  const fs::path fixed = scratch("exit-status-recover", true) / "fixed.mcap";
  const Result r = vtb("log recover " + file("zeroed.mcap").string() + " " + fixed.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("damaged ranges skipped"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("skipped "), std::string::npos) << "the ranges are listed\n" << r.output;
  const json j = json::parse(vtb("log info --json " + fixed.string()).output);
  EXPECT_TRUE(j["indexed"].get<bool>());
  EXPECT_GT(j["message_count"].get<std::uint64_t>(), messages_ / 2) << "the chunks after the block are kept";
}

}  // namespace
