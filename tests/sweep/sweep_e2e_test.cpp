// `vtb sweep` end to end: sweeps/quick.yaml, failed and killed workers, resume, shards + merge,
// bad sweep files, and sweep.html in headless Chromium.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "../support/headless_browser.hpp"
#include "../support/run_vtb.hpp"
#include "vtb/experiment/sweep_spec.hpp"

namespace vtb::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string source(const std::string& relative) { return (fs::path(VTB_SOURCE_DIR) / relative).string(); }

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// results.csv as rows of column -> value (the files hold no quoted commas in these tests,
/// except reasons, which are parsed with quotes respected).
std::vector<std::map<std::string, std::string>> read_csv(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> lines;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells{""};
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
      const char c = line[i];
      if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cells.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = !quoted;
      } else if (c == ',' && !quoted) {
        cells.emplace_back();
      } else {
        cells.back() += c;
      }
    }
    lines.push_back(cells);
  }
  std::vector<std::map<std::string, std::string>> rows;
  for (std::size_t r = 1; r < lines.size(); ++r) {
    std::map<std::string, std::string> row;
    EXPECT_EQ(lines[r].size(), lines[0].size()) << path << " row " << r;
    for (std::size_t c = 0; c < lines[0].size() && c < lines[r].size(); ++c) row[lines[0][c]] = lines[r][c];
    rows.push_back(row);
  }
  return rows;
}

/// The rows without the columns that depend on the machine's speed or on where the run lives.
std::vector<std::map<std::string, std::string>> deterministic(std::vector<std::map<std::string, std::string>> rows) {
  for (auto& row : rows) {
    row.erase("wall_time_s");
    row.erase("real_time_factor");
    row.erase("log");
  }
  return rows;
}

TEST(SweepEndToEnd, QuickSweepRunsEveryParameterSetAndSeed) {
  const fs::path out = scratch("sweep-quick");
  const Result r = vtb("sweep " + source("sweeps/quick.yaml") + " --out " + out.string() + " --jobs 2");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto rows = read_csv(out / "results.csv");
  ASSERT_EQ(rows.size(), 8u) << "2 x 2 values x 2 seeds";
  std::map<std::string, int> per_set;
  for (const auto& row : rows) {
    EXPECT_EQ(row.at("status"), "ok") << row.at("id") << ": " << row.at("reason");
    EXPECT_EQ(row.at("count.count"), "1001") << "50 Hz for 20 s, both ends included";
    EXPECT_GT(std::stod(row.at("count.rms")), 0.0);
    EXPECT_GT(std::stod(row.at("wall_time_s")), 0.0);
    EXPECT_EQ(row.at("id"), row.at("set") + "-s" + row.at("seed"));
    ++per_set[row.at("walk.sigma") + "," + row.at("offset.value")];
  }
  EXPECT_EQ(per_set.size(), 4u);
  for (const auto& [set, n] : per_set) EXPECT_EQ(n, 2) << set;
  // Same seed => same random walk: offset.value shifts count.mean by exactly its value.
  for (const auto& a : rows) {
    for (const auto& b : rows) {
      if (a.at("seed") == b.at("seed") && a.at("walk.sigma") == b.at("walk.sigma") && a.at("offset.value") == "0.0" &&
          b.at("offset.value") == "1.5") {
        EXPECT_NEAR(std::stod(b.at("count.mean")) - std::stod(a.at("count.mean")), 1.5, 1e-9);
      }
    }
  }
  const json sweep = json::parse(read_text(out / "sweep.json"));
  EXPECT_EQ(sweep["total_runs"], 8);
  EXPECT_EQ(sweep["runs"].size(), 8u);
  const std::string html = read_text(out / "sweep.html");
  EXPECT_NE(html.find("★ best"), std::string::npos);
  EXPECT_NE(r.output.find("best set"), std::string::npos) << r.output;
  // What quick.yaml's comment says: the smaller step wins, with the offset 1.5 (the walk drifts
  // below zero with these seeds).
  EXPECT_NE(r.output.find("walk.sigma=0.05 offset.value=1.5"), std::string::npos) << r.output;
  std::ifstream comment_in(source("sweeps/quick.yaml"));
  const std::string quick((std::istreambuf_iterator<char>(comment_in)), std::istreambuf_iterator<char>());
  EXPECT_NE(quick.find("with it the offset 1.5, not 0"), std::string::npos) << "the comment states the winner";
  // The last progress line counts runs once: "done (8 of 8 runs) in 1.23 s, 0 failed".
  EXPECT_NE(r.output.find("sweep quick: done (8 of 8 runs) in "), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find(" s runs"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(out / "runs" / rows[0].at("id") / "log.txt"));
}

TEST(SweepEndToEnd, ResumeSkipsFinishedRuns) {
  const fs::path out = scratch("sweep-resume");
  ASSERT_EQ(vtb("sweep " + source("sweeps/quick.yaml") + " --out " + out.string() + " --jobs 2 -q").status, 0);
  const auto rows = read_csv(out / "results.csv");
  ASSERT_EQ(rows.size(), 8u);
  std::map<std::string, fs::file_time_type> written;
  for (const auto& row : rows) written[row.at("id")] = fs::last_write_time(out / "runs" / row.at("id") / "summary.json");
  const std::string redo = rows[5].at("id");
  fs::remove_all(out / "runs" / redo);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));  // a rerun would get a later mtime

  const Result again = vtb("sweep " + source("sweeps/quick.yaml") + " --out " + out.string() + " --jobs 2");
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_NE(again.output.find("resuming: 7 of 8 runs already finished"), std::string::npos) << again.output;
  EXPECT_NE(again.output.find("1 ran (0 failed), 7 resumed"), std::string::npos) << again.output;
  for (const auto& [id, time] : written) {
    const auto now = fs::last_write_time(out / "runs" / id / "summary.json");
    if (id == redo) EXPECT_GT(now, time) << id << " was run again";
    else EXPECT_EQ(now, time) << id << " was skipped";
  }
  EXPECT_EQ(deterministic(read_csv(out / "results.csv")), deterministic(rows));
}

TEST(SweepEndToEnd, ShardsMergedEqualTheUnshardedSweep) {
  const fs::path whole = scratch("sweep-whole");
  const fs::path s0 = scratch("sweep-shard0");
  const fs::path s1 = scratch("sweep-shard1");
  const fs::path merged = scratch("sweep-merged");
  ASSERT_EQ(vtb("sweep " + source("sweeps/quick.yaml") + " --out " + whole.string() + " --jobs 2 -q").status, 0);
  ASSERT_EQ(vtb("sweep " + source("sweeps/quick.yaml") + " --out " + s0.string() + " --shard 0/2 -q").status, 0);
  ASSERT_EQ(vtb("sweep " + source("sweeps/quick.yaml") + " --out " + s1.string() + " --shard 1/2 -q").status, 0);
  const auto rows0 = read_csv(s0 / "results.csv");
  const auto rows1 = read_csv(s1 / "results.csv");
  EXPECT_EQ(rows0.size(), 4u);
  EXPECT_EQ(rows1.size(), 4u);
  for (const auto& a : rows0) {
    for (const auto& b : rows1) EXPECT_NE(a.at("id"), b.at("id")) << "shards are disjoint";
  }
  const Result m = vtb("sweep merge " + s0.string() + " " + s1.string() + " --out " + merged.string());
  ASSERT_EQ(m.status, 0) << m.output;
  EXPECT_NE(m.output.find("8 of 8 runs"), std::string::npos) << m.output;
  EXPECT_EQ(deterministic(read_csv(merged / "results.csv")), deterministic(read_csv(whole / "results.csv")));
  EXPECT_TRUE(fs::exists(merged / "sweep.html"));
  // Merged logs point at the shard directories.
  const auto merged_rows = read_csv(merged / "results.csv");
  EXPECT_TRUE(fs::exists(merged / merged_rows[0].at("log"))) << merged_rows[0].at("log");

  // Results of another sweep do not merge.
  const fs::path other = scratch("sweep-other");
  ASSERT_NE(vtb("sweep " + source("tests/fixtures/sweep-timeout.yaml") + " --out " + other.string() + " -q --timeout 0.5").status, 2);
  const Result bad = vtb("sweep merge " + s0.string() + " " + other.string() + " --out " + scratch("sweep-bad-merge").string());
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("different sweep"), std::string::npos) << bad.output;
  // Nor does a rerun of another sweep into an existing directory.
  const Result mixed = vtb("sweep " + source("tests/fixtures/sweep-timeout.yaml") + " --out " + s0.string() + " -q");
  EXPECT_EQ(mixed.status, 2) << mixed.output;
}

TEST(SweepEndToEnd, CrashedAndTimedOutRunsAreRecordedAndTheSweepGoesOn) {
  const fs::path out = scratch("sweep-timeout");
  const Result r = vtb("sweep " + source("tests/fixtures/sweep-timeout.yaml") + " --out " + out.string() + " --jobs 2");
  EXPECT_EQ(r.status, 1) << "failed runs make the sweep's exit status 1\n" << r.output;
  EXPECT_NE(r.output.find("2 of 4 runs failed"), std::string::npos) << r.output;
  const auto rows = read_csv(out / "results.csv");
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0].at("status"), "ok");
  EXPECT_EQ(rows[0].at("count.count"), "1");
  EXPECT_EQ(rows[1].at("status"), "failed");
  EXPECT_NE(rows[1].at("reason").find("timeout after 5 s"), std::string::npos) << rows[1].at("reason");
  EXPECT_GE(std::stod(rows[1].at("wall_time_s")), 5.0);
  EXPECT_EQ(rows[1].at("count.count"), "");
  EXPECT_EQ(rows[2].at("status"), "failed");
  EXPECT_NE(rows[2].at("reason").find("exit status 2"), std::string::npos) << rows[2].at("reason");
  EXPECT_NE(rows[2].at("reason").find("rate_hz"), std::string::npos) << "the worker's error is quoted: " << rows[2].at("reason");
  EXPECT_TRUE(fs::exists(out / rows[2].at("log")));
  EXPECT_EQ(rows[3].at("status"), "ok");
  EXPECT_NE(read_text(out / "sweep.html").find("Failed runs (2)"), std::string::npos);
}

TEST(SweepEndToEnd, AWorkerKilledMidSweepIsRecordedFailed) {
  const fs::path out = scratch("sweep-killed");
  const std::string sweep_file = source("tests/fixtures/sweep-hang.yaml");
  const auto spec = experiment::load_sweep(sweep_file);
  std::vector<std::string> hanging;
  for (const auto& run : experiment::expand_runs(spec)) {
    if (spec.sets[run.set_index].values[0].second == 1000.0) hanging.push_back(run.id);
  }
  ASSERT_EQ(hanging.size(), 2u);

  Result result;
  std::thread sweep([&] { result = vtb("sweep " + sweep_file + " --out " + out.string() + " --jobs 2"); });
  // Kill each hanging worker with SIGKILL as soon as it is running (its pid file appears).
  std::size_t killed = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  std::vector<bool> done(hanging.size(), false);
  while (killed < hanging.size() && std::chrono::steady_clock::now() < deadline) {
    for (std::size_t i = 0; i < hanging.size(); ++i) {
      const fs::path pid_file = out / "runs" / hanging[i] / "worker.pid";
      if (done[i] || !fs::exists(pid_file)) continue;
      std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let it get going
      const pid_t pid = std::stoi(read_text(pid_file));
      ASSERT_GT(pid, 1);
      ASSERT_EQ(::kill(pid, SIGKILL), 0);
      done[i] = true;
      ++killed;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  sweep.join();
  ASSERT_EQ(killed, 2u) << result.output;
  EXPECT_EQ(result.status, 1) << result.output;
  const auto rows = read_csv(out / "results.csv");
  ASSERT_EQ(rows.size(), 6u) << "the other runs completed";
  std::size_t ok = 0;
  for (const auto& row : rows) {
    const bool is_hanging = std::find(hanging.begin(), hanging.end(), row.at("id")) != hanging.end();
    if (is_hanging) {
      EXPECT_EQ(row.at("status"), "failed");
      EXPECT_NE(row.at("reason").find("killed by signal 9 (SIGKILL"), std::string::npos) << row.at("reason");
    } else {
      EXPECT_EQ(row.at("status"), "ok") << row.at("reason");
      ++ok;
    }
  }
  EXPECT_EQ(ok, 4u);
  EXPECT_FALSE(fs::exists(out / "runs" / hanging[0] / "worker.pid")) << "the pid file goes when the worker does";
}

TEST(SweepEndToEnd, InterruptKillsTheWorkersAndKeepsTheFinishedRuns) {
  const fs::path out = scratch("sweep-interrupt", true);
  const std::string sweep_file = source("tests/fixtures/sweep-hang.yaml");
  const auto spec = experiment::load_sweep(sweep_file);
  const auto runs = experiment::expand_runs(spec);
  // Runs 0 and 1 finish at once; 2 and 3 hang (threshold 1000) with --jobs 2.
  const pid_t sweep = ::fork();
  if (sweep == 0) {
    const int log = ::open((out / "sweep.log").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(log, STDOUT_FILENO);
    ::dup2(log, STDERR_FILENO);
    ::execl(VTB_EXECUTABLE, VTB_EXECUTABLE, "sweep", sweep_file.c_str(), "--out", out.c_str(), "--jobs", "2",
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ASSERT_GT(sweep, 0);
  std::vector<pid_t> workers;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (workers.size() < 2 && std::chrono::steady_clock::now() < deadline) {
    workers.clear();
    for (const std::size_t i : {2u, 3u}) {
      const fs::path pid_file = out / "runs" / runs[i].id / "worker.pid";
      if (fs::exists(pid_file) && !read_text(pid_file).empty()) workers.push_back(std::stoi(read_text(pid_file)));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(workers.size(), 2u) << read_text(out / "sweep.log");
  ASSERT_EQ(::kill(sweep, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(sweep, &status, 0), sweep);
  ASSERT_TRUE(WIFEXITED(status)) << read_text(out / "sweep.log");
  EXPECT_EQ(WEXITSTATUS(status), 130);
  EXPECT_NE(read_text(out / "sweep.log").find("rerun the same command to resume"), std::string::npos);
  for (const pid_t w : workers) EXPECT_NE(::kill(w, 0), 0) << "worker " << w << " is gone";
  const auto rows = read_csv(out / "results.csv");
  ASSERT_EQ(rows.size(), 2u) << "the finished runs are kept, the interrupted ones are not recorded";
  EXPECT_EQ(rows[0].at("id"), runs[0].id);
  EXPECT_EQ(rows[1].at("id"), runs[1].id);
  EXPECT_EQ(rows[0].at("status"), "ok");
}

TEST(SweepEndToEnd, BadSweepFilesExit2WithFileAndLine) {
  const fs::path out = scratch("sweep-bad");
  const Result misspelled = vtb("sweep " + source("tests/fixtures/bad/sweep-misspelled.yaml") + " --out " + out.string());
  EXPECT_EQ(misspelled.status, 2) << misspelled.output;
  EXPECT_NE(misspelled.output.find("sweep-misspelled.yaml:3:1"), std::string::npos) << misspelled.output;
  EXPECT_NE(misspelled.output.find("did you mean 'parameters'"), std::string::npos) << misspelled.output;
  const Result param = vtb("sweep " + source("tests/fixtures/bad/sweep-unknown-param.yaml") + " --out " + out.string());
  EXPECT_EQ(param.status, 2) << param.output;
  EXPECT_NE(param.output.find("sweep-unknown-param.yaml:6:5"), std::string::npos) << param.output;
  EXPECT_NE(param.output.find("did you mean 'sigma'"), std::string::npos) << param.output;
  EXPECT_FALSE(fs::exists(out / "runs")) << "nothing runs when the file is bad";
  EXPECT_EQ(vtb("sweep " + source("sweeps/quick.yaml") + " --out " + out.string() + " --shard 2/2").status, 2);
}

// Issue target: global initialization over the whole forest stand converges within 5 s of sim
// time on >= 19 of 20 seeds (each seed a different stand and map). Converged = a kEstimate within
// 5 s and a final error < 1 m (a wrong convergence ends tens of metres off). Measured (10 s runs):
// 200 000 particles: 20 of 20, converged after 0.9 s (10 global-search iterations), final errors
// 0.02-0.16 m; 50 000 particles: 17 of 20 (3 seeds lock onto a wrong stretch of the stand).
TEST(SweepEndToEnd, ForestGlobalInitializationConvergesOnNineteenOfTwentySeeds) {
  const fs::path out = scratch("sweep-forest-init");
  fs::create_directories(out);
  // sweeps/forest-global-init.yaml with only the scenario's own particle count (200 000) and 3 s
  // per run (convergence takes 0.9 s): the CI-sized version of the same sweep.
  std::string text = read_text(source("sweeps/forest-global-init.yaml"));
  const auto replace = [&](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  replace("visual_gps.global_particles: [50000, 200000]", "visual_gps.global_particles: [200000]");
  replace("duration: 6", "duration: 3");
  replace("scenario: ../scenarios/forest.yaml", "scenario: " + source("scenarios/forest.yaml"));
  std::ofstream(out / "forest-init.yaml") << text;
  const Result r = vtb("sweep " + (out / "forest-init.yaml").string() + " --out " + (out / "sweep").string() +
                       " --jobs 2 -q");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto rows = read_csv(out / "sweep" / "results.csv");
  ASSERT_EQ(rows.size(), 20u);
  int converged = 0, runs = 0;
  for (const auto& row : rows) {
    ASSERT_EQ(row.at("status"), "ok") << row.at("id") << ": " << row.at("reason");
    if (row.at("visual_gps.global_particles") != "200000") continue;
    ++runs;
    const std::string t = row.at("convergence_time_s"), e = row.at("final_error_m");
    if (!t.empty() && !e.empty() && std::stod(t) <= 5.0 && std::stod(e) < 1.0) ++converged;
  }
  EXPECT_EQ(runs, 20);
  EXPECT_GE(converged, 19);
  EXPECT_TRUE(fs::exists(out / "sweep" / "sweep.html"));
}

TEST(SweepEndToEnd, SweepHtmlRendersInHeadlessChromium) {
  const auto chromium = chromium_binary();
  if (!chromium) GTEST_SKIP() << "chromium is not installed (scripts/install-deps)";
  const fs::path out = scratch("sweep-chromium");
  ASSERT_EQ(vtb("sweep " + source("sweeps/quick.yaml") + " --out " + out.string() + " --jobs 2 -q").status, 0);
  const fs::path shot = out / "sweep.png";
  const RenderedPage page = render_page("timeout 60 " + *chromium, out / "sweep.html", out, shot, "1280,2000");
  ASSERT_EQ(page.status, 0) << page.log;
  // The rendered DOM holds one plot per (metric, varied parameter): 5 metrics x 2 parameters, each
  // with its points (8 runs).
  EXPECT_EQ(count_of(page.dom, "<svg"), 10u);
  EXPECT_EQ(count_of(page.dom, "<circle"), 80u);
  EXPECT_NE(page.dom.find("★ best"), std::string::npos);
  ASSERT_TRUE(fs::exists(shot));
  EXPECT_GT(fs::file_size(shot), 20000u) << "a rendered page, not a blank image";
  // Page errors (script errors, failed loads) appear as CONSOLE lines in Chromium's log.
  EXPECT_EQ(page.log.find(":CONSOLE"), std::string::npos) << page.log;  // e.g. INFO:CONSOLE:1] "Uncaught ..."
  EXPECT_EQ(page.log.find("Failed to load resource"), std::string::npos) << page.log;
}

}  // namespace
}  // namespace vtb::test
