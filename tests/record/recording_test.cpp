// Recording end to end through the `vtb` command: determinism, replay, crash safety, bad files.

#include <gtest/gtest.h>

#include "../support/run_vtb.hpp"
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using vtb::test::Result;
const auto& sh = vtb::test::run_shell;

const std::string kVtb = VTB_EXECUTABLE;
const std::string kSource = VTB_SOURCE_DIR;

fs::path scratch(const std::string& name) { return vtb::test::scratch(name, true); }

/// record-demo.yaml with a compression, written into `dir`.
std::string demo_scenario(const fs::path& dir, const std::string& compression = "zstd") {
  std::ifstream in(kSource + "/tests/fixtures/record-demo.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  for (auto at = s.find("@COMPRESSION@"); at != std::string::npos; at = s.find("@COMPRESSION@")) s.replace(at, 13, compression);
  const fs::path path = dir / "record-demo.yaml";
  std::ofstream(path) << s;
  return path.string();
}

/// `vtb log cat` lines of one topic, by topic.
std::map<std::string, std::vector<json>> messages(const fs::path& file) {
  const Result r = sh(kVtb + " log cat " + file.string());
  EXPECT_EQ(r.status, 0) << r.output;
  std::map<std::string, std::vector<json>> by_topic;
  std::stringstream lines(r.output);
  for (std::string line; std::getline(lines, line);) {
    const json j = json::parse(line);
    by_topic[j["topic"].get<std::string>()].push_back(j);
  }
  return by_topic;
}

TEST(Recording, SameScenarioAndSeedGiveIdenticalRecordings) {
  const fs::path dir = scratch("rec-determinism");
  const std::string scenario = demo_scenario(dir);
  ASSERT_EQ(sh(kVtb + " run " + scenario + " -q --out " + (dir / "a").string()).status, 0);
  ASSERT_EQ(sh(kVtb + " run " + scenario + " -q --out " + (dir / "b").string()).status, 0);
  const Result a = sh(kVtb + " log cat " + (dir / "a/recording.mcap").string());
  const Result b = sh(kVtb + " log cat " + (dir / "b/recording.mcap").string());
  ASSERT_EQ(a.status, 0);
  EXPECT_GT(a.output.size(), 10000u);
  EXPECT_EQ(a.output, b.output) << "same scenario and seed must give the same message payloads";
  // The runtime parameter change is recorded as an event.
  const auto by_topic = messages(dir / "a/recording.mcap");
  ASSERT_EQ(by_topic.at("board.events").size(), 1u);
  EXPECT_EQ(by_topic.at("board.events")[0]["message"]["data"]["data"]["new"], -1.0);
  // A different seed gives different payloads.
  ASSERT_EQ(sh(kVtb + " run " + scenario + " -q --seed 22 --out " + (dir / "c").string()).status, 0);
  EXPECT_NE(sh(kVtb + " log cat " + (dir / "c/recording.mcap").string()).output, a.output);
}

/// record-camera.yaml (sim.camera) with a compression and an image view, written into `dir`.
std::string camera_scenario(const fs::path& dir, const std::string& images) {
  std::ifstream in(kSource + "/tests/fixtures/record-camera.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  for (auto at = s.find("@COMPRESSION@"); at != std::string::npos; at = s.find("@COMPRESSION@")) s.replace(at, 13, "zstd");
  for (auto at = s.find("@IMAGES@"); at != std::string::npos; at = s.find("@IMAGES@")) s.replace(at, 8, images);
  const fs::path path = dir / ("record-camera-" + images + ".yaml");
  std::ofstream(path) << s;
  return path.string();
}

TEST(Recording, CameraImagesAreRecordedWithTheirViewsAndCatDeterministically) {
  const fs::path dir = scratch("rec-camera");
  const std::string scenario = camera_scenario(dir, "png");
  ASSERT_EQ(sh(kVtb + " run " + scenario + " -q --out " + (dir / "a").string()).status, 0);
  ASSERT_EQ(sh(kVtb + " run " + scenario + " -q --out " + (dir / "b").string()).status, 0);
  const Result a = sh(kVtb + " log cat " + (dir / "a/recording.mcap").string() + " --topic camera.image");
  const Result b = sh(kVtb + " log cat " + (dir / "b/recording.mcap").string() + " --topic camera.image");
  ASSERT_EQ(a.status, 0) << a.output;
  EXPECT_EQ(a.output, b.output) << "same scenario and seed must give the same image bytes";
  const auto by_topic = messages(dir / "a/recording.mcap");
  const auto& images = by_topic.at("camera.image");
  ASSERT_EQ(images.size(), 16u);  // 5 Hz over [0, 3] s
  const json& first = images[0]["message"]["data"];
  EXPECT_EQ(first["width"], 64);
  EXPECT_EQ(first["height"], 48);
  EXPECT_EQ(first["encoding"], "rgb8");
  EXPECT_EQ(first["step"], 192);
  EXPECT_EQ(first["data"].get<std::string>().size(), 64u * 48u * 3u / 3u * 4u);  // base64 of 9216 bytes
  EXPECT_GT(first["fx_px"].get<double>(), 50.0);
  // The views: PNG for the camera image, RawImage (32FC1) for the depth image, one per sample.
  const auto& png = by_topic.at("camera.image/foxglove");
  ASSERT_EQ(png.size(), images.size());
  EXPECT_EQ(png[0]["message"]["format"], "png");
  EXPECT_EQ(png[0]["message"]["frame_id"], "camera_optical");
  const auto& depth = by_topic.at("camera.depth/foxglove");
  ASSERT_EQ(depth.size(), images.size());
  EXPECT_EQ(depth[0]["message"]["encoding"], "32FC1");
  EXPECT_EQ(depth[0]["message"]["step"], 256);
  // The optical frame hangs below the camera's mount in the fixed transforms, and the camera's
  // calibration comes beside its images.
  bool optical = false;
  for (const auto& t : by_topic.at("frames/foxglove/transforms")[0]["message"]["transforms"]) {
    optical = optical || (t["parent_frame_id"] == "camera" && t["child_frame_id"] == "camera_optical");
  }
  EXPECT_TRUE(optical);
  const auto& calibration = by_topic.at("camera.image/foxglove/calibration");
  ASSERT_EQ(calibration.size(), images.size());
  EXPECT_EQ(calibration[0]["message"]["frame_id"], "camera_optical");
  EXPECT_EQ(calibration[0]["message"]["K"][0], first["fx_px"]);
  // A different seed (another world) gives other pictures.
  ASSERT_EQ(sh(kVtb + " run " + scenario + " -q --seed 6 --out " + (dir / "c").string()).status, 0);
  EXPECT_NE(sh(kVtb + " log cat " + (dir / "c/recording.mcap").string() + " --topic camera.image").output, a.output);
}

TEST(Recording, MetadataMakesTheRunReproducible) {
  const fs::path dir = scratch("rec-metadata");
  ASSERT_EQ(sh(kVtb + " run " + demo_scenario(dir) + " -q --out " + dir.string()).status, 0);
  const Result info = sh(kVtb + " log info --json " + (dir / "recording.mcap").string());
  ASSERT_EQ(info.status, 0) << info.output;
  const json j = json::parse(info.output);
  EXPECT_EQ(j["profile"], "vtb");
  EXPECT_EQ(j["metadata"], json::array({"vtb.scenario", "vtb.run", "vtb.frames"}));
  EXPECT_TRUE(j["indexed"].get<bool>());
  // Foxglove views exist for pose/scan types only; this scenario has scalars: no views.
  for (const auto& c : j["channels"]) EXPECT_EQ(c["topic"].get<std::string>().find("/foxglove"), std::string::npos);
}

TEST(Recording, ReplayedChainReproducesTheOriginalOutputsBitIdentically) {
  const fs::path dir = scratch("rec-replay");
  ASSERT_EQ(sh(kVtb + " run " + demo_scenario(dir) + " -q --out " + (dir / "orig").string()).status, 0);
  const Result replay = sh(kVtb + " replay " + (dir / "orig/recording.mcap").string() + " --scenario " + kSource +
                           "/tests/fixtures/replay-chain.yaml -q --out " + (dir / "replay").string() + " --record " +
                           (dir / "replay/recording.mcap").string());
  ASSERT_EQ(replay.status, 0) << replay.output;
  const auto original = messages(dir / "orig/recording.mcap");
  const auto replayed = messages(dir / "replay/recording.mcap");
  for (const char* topic : {"gain.out", "sum.out"}) {
    ASSERT_TRUE(replayed.count(topic)) << topic;
    const auto& a = original.at(topic);
    const auto& b = replayed.at(topic);
    ASSERT_EQ(a.size(), b.size()) << topic;
    ASSERT_GT(a.size(), 300u);
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(a[i]["log_time_ns"], b[i]["log_time_ns"]) << topic << " #" << i;
      ASSERT_EQ(a[i]["message"]["data"].dump(), b[i]["message"]["data"].dump()) << topic << " #" << i;
    }
  }
  const json summary = json::parse(std::ifstream(dir / "replay/summary.json"));
  EXPECT_EQ(summary["components"]["replay"]["type"], "playback.mcap");
  EXPECT_EQ(summary["components"]["replay"]["report"]["published"], 400 + 1 + 12 + 1);
}

TEST(Recording, KilledRecorderLosesAtMostTheOpenChunkAndRecovers) {
  const fs::path dir = scratch("rec-kill");
  const std::string out = (dir / "run").string();
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string scenario = kSource + "/tests/fixtures/record-realtime.yaml";
    const int devnull = ::open("/dev/null", O_WRONLY);
    dup2(devnull, 1);
    dup2(devnull, 2);
    execl(kVtb.c_str(), kVtb.c_str(), "run", scenario.c_str(), "-q", "--out", out.c_str(), nullptr);
    _exit(127);
  }
  const auto started = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::milliseconds(3500));
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  int status = 0;
  waitpid(pid, &status, 0);
  const double alive_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  ASSERT_TRUE(WIFSIGNALED(status));

  // The recording is written under a temporary name and renamed only when complete: a killed
  // run leaves it as recording.mcap.partial-PID, never a damaged file under the output's name.
  EXPECT_FALSE(fs::exists(dir / "run/recording.mcap"));
  const fs::path broken = dir / ("run/recording.mcap.partial-" + std::to_string(pid));
  ASSERT_TRUE(fs::exists(broken));
  EXPECT_NE(sh(kVtb + " log info --json " + broken.string()).output.find("\"truncated\": true"), std::string::npos);
  const fs::path fixed = dir / "recovered.mcap";
  const Result recover = sh(kVtb + " log recover " + broken.string() + " " + fixed.string());
  ASSERT_EQ(recover.status, 0) << recover.output;
  const Result info = sh(kVtb + " log info --json " + fixed.string());
  ASSERT_EQ(info.status, 0) << info.output;
  const json j = json::parse(info.output);
  EXPECT_TRUE(j["indexed"].get<bool>());
  // The process ran ~3.5 s of wall time at real-time pace; chunks close every second of sim time,
  // so everything but the open chunk (≤ 1 s) survives. Start-up (building the board) takes some
  // of the wall time, hence the extra 1 s of slack; this is a lower bound only.
  const double kept_s = j["end_time_ns"].get<double>() * 1e-9;
  EXPECT_GE(kept_s, alive_s - 1.0 - 1.0) << "recovered " << kept_s << " s of " << alive_s << " s";
  EXPECT_GE(j["message_count"].get<int>(), static_cast<int>(200 * 1.0));
}

TEST(Recording, BadFilesAreClearErrors) {
  const fs::path dir = scratch("rec-bad");
  const fs::path bad = dir / "garbage.mcap";
  std::ofstream(bad) << "this is not an MCAP file at all";
  const Result info = sh(kVtb + " log info " + bad.string());
  EXPECT_EQ(info.status, 2) << info.output;
  EXPECT_NE(info.output.find(bad.string()), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("offset"), std::string::npos) << info.output;
  const Result cat = sh(kVtb + " log cat " + bad.string());
  EXPECT_EQ(cat.status, 2) << cat.output;
  const Result missing = sh(kVtb + " replay " + (dir / "none.mcap").string() + " --scenario " + kSource +
                            "/tests/fixtures/replay-chain.yaml -q");
  EXPECT_EQ(missing.status, 2) << missing.output;
  // A scenario whose inputs are not in the recording: an error naming the connection's line.
  ASSERT_EQ(sh(kVtb + " run " + demo_scenario(dir) + " -q --out " + (dir / "orig").string()).status, 0);
  const Result unrelated = sh(kVtb + " replay " + (dir / "orig/recording.mcap").string() + " --scenario " + kSource +
                              "/tests/fixtures/bad/unknown_port.yaml -q");
  EXPECT_EQ(unrelated.status, 2) << unrelated.output;
}

}  // namespace

namespace {

TEST(Recording, ReplayedSensorTopicsGiveBitIdenticalErrorModelOutputs) {
  // The default scenario: its simulated sensors (and the rover) are replaced by the recording;
  // the error models run again with the same seeds and must publish the very same payloads.
  const fs::path dir = scratch("rec-replay-sim");
  const std::string mars = kSource + "/scenarios/mars-traverse.yaml";
  const Result run = sh(kVtb + " run " + mars + " -q --duration 3 --out " + (dir / "orig").string() + " --record " +
                        (dir / "orig.mcap").string());
  ASSERT_EQ(run.status, 0) << run.output;
  const Result replay = sh(kVtb + " replay " + (dir / "orig.mcap").string() + " --scenario " + mars + " -q --out " +
                           (dir / "replay").string() + " --record " + (dir / "replay.mcap").string());
  ASSERT_EQ(replay.status, 0) << replay.output;
  const json summary = json::parse(std::ifstream(dir / "replay/summary.json"));
  EXPECT_FALSE(summary["components"].contains("laser_front")) << "the simulated sensor is replaced";
  const auto original = messages(dir / "orig.mcap");
  const auto replayed = messages(dir / "replay.mcap");
  for (const char* topic : {"laser_limits.out", "odometry_error.out", "imu_error.out"}) {
    ASSERT_TRUE(original.count(topic) && replayed.count(topic)) << topic;
    const auto& a = original.at(topic);
    const auto& b = replayed.at(topic);
    ASSERT_EQ(a.size(), b.size()) << topic;
    ASSERT_GT(a.size(), 20u) << topic;
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(a[i]["log_time_ns"], b[i]["log_time_ns"]) << topic << " #" << i;
      ASSERT_EQ(a[i]["message"]["data"].dump(), b[i]["message"]["data"].dump()) << topic << " #" << i;
    }
  }
}

}  // namespace

namespace {

/// The non-view topics of a recording (`vtb log info --json`), with their message counts.
std::map<std::string, int> data_topics(const fs::path& file) {
  const Result info = sh(kVtb + " log info --json " + file.string());
  EXPECT_EQ(info.status, 0) << info.output;
  std::map<std::string, int> topics;
  const json j = json::parse(info.output);
  for (const auto& c : j["channels"]) {
    const auto topic = c["topic"].get<std::string>();
    if (topic.find("/foxglove") == std::string::npos) topics[topic] = c["message_count"].get<int>();
  }
  return topics;
}

struct ShippedCase {
  const char* scenario;
  const char* duration;
  bool own_recording;  // the scenario has a record section (else: --record every output)
};

class ShippedScenario : public ::testing::TestWithParam<ShippedCase> {};

TEST_P(ShippedScenario, ReplaysItsOwnRecording) {
  const ShippedCase c = GetParam();
  const fs::path dir = scratch(std::string("replay-shipped-") + c.scenario);
  const std::string scenario = kSource + "/scenarios/" + c.scenario + ".yaml";
  const fs::path recording = dir / "orig" / "recording.mcap";
  const Result run = sh(kVtb + " run " + scenario + " -q --duration " + c.duration + " --out " + (dir / "orig").string() +
                        (c.own_recording ? std::string() : " --record " + recording.string()));
  ASSERT_EQ(run.status, 0) << run.output;
  const Result replay = sh(kVtb + " replay " + recording.string() + " --scenario " + scenario + " -q --out " +
                           (dir / "replay").string());
  ASSERT_EQ(replay.status, 0) << replay.output;
  const json summary = json::parse(std::ifstream(dir / "replay" / "summary.json"));
  EXPECT_FALSE(summary["replaced_by_recording"].empty()) << "the recording stands in for the scenario's sources";
  if (!c.own_recording) return;
  // The scenario's record section selects the same topics on the replay board as in the run.
  const auto original = data_topics(recording);
  const auto replayed = data_topics(dir / "replay" / "recording.mcap");
  ASSERT_FALSE(original.empty());
  EXPECT_EQ(original.size(), replayed.size());
  for (const auto& [topic, count] : original) {
    ASSERT_TRUE(replayed.count(topic)) << topic;
    EXPECT_GT(replayed.at(topic), 0) << topic;
  }
}

INSTANTIATE_TEST_SUITE_P(Recording, ShippedScenario,
                         ::testing::Values(ShippedCase{"board-demo", "3", false}, ShippedCase{"forest", "3", false},
                                           ShippedCase{"mars-camera", "2", true}, ShippedCase{"mars-traverse", "3", true}),
                         [](const auto& param_info) {
                           std::string name = param_info.param.scenario;
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

TEST(Recording, LogCatReadsWhatATruncatedRecordingHoldsAndRecoverKeepsEmptyChannels) {
  const fs::path dir = scratch("rec-truncated");
  const fs::path file = dir / "all.mcap";
  // board-demo records every output; board.events gets its first message at t = 10 s (the
  // schedule), so a file cut at a quarter has that channel without messages.
  ASSERT_EQ(sh(kVtb + " run " + kSource + "/scenarios/board-demo.yaml -q --out " + (dir / "run").string() + " --record " +
               file.string())
                .status,
            0);
  const auto complete = data_topics(file);
  ASSERT_TRUE(complete.count("board.events"));
  fs::resize_file(file, fs::file_size(file) / 4);
  const Result info = sh(kVtb + " log info --json " + file.string());
  ASSERT_EQ(info.status, 0) << info.output;
  EXPECT_TRUE(json::parse(info.output)["truncated"].get<bool>());

  const Result cat = sh(kVtb + " log cat " + file.string() + " --topic walk.out");
  EXPECT_EQ(cat.status, 0) << cat.output;
  std::size_t lines = 0;
  std::stringstream in(cat.output);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("{\"topic\":\"walk.out\"", 0) == 0) ++lines;
  }
  EXPECT_GT(lines, 100U) << cat.output.substr(0, 2000);
  EXPECT_NE(cat.output.find("vtb log recover"), std::string::npos) << "the note names the repair";

  const fs::path fixed = dir / "fixed.mcap";
  const Result recover = sh(kVtb + " log recover " + file.string() + " " + fixed.string());
  ASSERT_EQ(recover.status, 0) << recover.output;
  const auto recovered = data_topics(fixed);
  for (const auto& [topic, count] : complete) EXPECT_TRUE(recovered.count(topic)) << topic << " was dropped";
  EXPECT_EQ(recovered.at("board.events"), 0);

  // What cannot be read at all is refused with the command that repairs files, not a function.
  const fs::path garbage = dir / "garbage.mcap";
  std::ofstream(garbage) << "this is not an MCAP file at all";
  const Result bad = sh(kVtb + " log cat " + garbage.string());
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("vtb log recover"), std::string::npos) << bad.output;
  EXPECT_EQ(bad.output.find("vtb::mcap"), std::string::npos) << bad.output;
  const Result replay = sh(kVtb + " replay " + file.string() + " --scenario " + kSource + "/scenarios/board-demo.yaml -q --out " +
                           (dir / "replay").string());
  EXPECT_EQ(replay.status, 2) << replay.output;
  EXPECT_NE(replay.output.find("vtb log recover"), std::string::npos) << replay.output;
  EXPECT_EQ(replay.output.find("vtb::mcap"), std::string::npos) << replay.output;
}

}  // namespace
