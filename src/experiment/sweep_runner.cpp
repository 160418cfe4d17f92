#include "vtb/experiment/sweep_runner.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <fstream>
#include <thread>

#include "vtb/core/error.hpp"
#include "vtb/core/output_path.hpp"
#include "vtb/experiment/sweep_html.hpp"

namespace vtb::experiment {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

void RunnerOptions::validate() const {
  if (executable.empty()) throw InputError("the sweep runner needs the vtb executable");
  if (out_dir.empty()) throw InputError("a sweep needs --out DIR");
  if (jobs < 1) throw InputError("--jobs must be at least 1");
  if (timeout_s && !(*timeout_s >= 0.0)) throw InputError("--timeout must be >= 0 seconds (0 = no limit)");
  if (shard.count < 1 || shard.index >= shard.count) throw InputError("bad shard " + shard.to_string());
}

namespace {

std::optional<json> read_json(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return std::nullopt;
  try {
    return json::parse(in);
  } catch (const json::exception&) {
    return std::nullopt;
  }
}

/// The last non-empty line of a log (the worker's error message, usually).
std::string last_log_line(const fs::path& log) {
  std::ifstream in(log);
  std::string line;
  std::string last;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  }
  if (last.size() > 300) last = last.substr(0, 300) + "...";
  return last;
}

struct Worker {
  pid_t pid = -1;
  RunRecord record;
  fs::path dir;
  Clock::time_point started;
  bool timed_out = false;
};

/// Starts `argv` in its own process group with stdout and stderr into `log`.
pid_t spawn(const std::vector<std::string>& args, const fs::path& log) {
  const int log_fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log_fd < 0) throw RuntimeError(fmt::format("cannot write {}: {}", log.string(), std::strerror(errno)));
  const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    // Child: only async-signal-safe calls until exec.
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // the sweep itself killed: its workers go too
    ::dup2(log_fd, STDOUT_FILENO);
    ::dup2(log_fd, STDERR_FILENO);
    if (null_fd >= 0) ::dup2(null_fd, STDIN_FILENO);
    ::execv(argv[0], argv.data());
    const char msg[] = "vtb sweep: cannot execute the worker\n";
    [[maybe_unused]] const auto n = ::write(STDERR_FILENO, msg, sizeof msg - 1);
    ::_exit(127);
  }
  ::close(log_fd);
  if (null_fd >= 0) ::close(null_fd);
  if (pid < 0) throw RuntimeError(fmt::format("fork failed: {}", std::strerror(errno)));
  ::setpgid(pid, pid);  // also here: whichever runs first, the group exists before we might kill it
  return pid;
}

std::vector<std::string> worker_args(const SweepSpec& spec, const RunnerOptions& options, const RunSpec& run,
                                     const fs::path& dir) {
  std::vector<std::string> args{options.executable.string(), "run", fs::weakly_canonical(spec.scenario).string(),
                                "--out", dir.string(), "--quiet", "--seed", std::to_string(run.seed),
                                "--threads", std::to_string(options.threads_per_run)};
  if (spec.duration_s) {
    args.emplace_back("--duration");
    args.push_back(fmt::format("{}", *spec.duration_s));
  }
  for (const auto& a : spec.sets[run.set_index].assignments()) {
    args.emplace_back("--set");
    args.push_back(a);
  }
  return args;
}

std::string signal_text(int sig) {
  const char* name = ::sigabbrev_np(sig);
  const char* what = ::strsignal(sig);
  return fmt::format("killed by signal {} ({}{}{})", sig, name ? "SIG" : "", name ? name : "", what ? std::string(name ? ", " : "") + what : "");
}

void insert_sorted(SweepResults& results, RunRecord record) {
  const auto at = std::lower_bound(results.runs.begin(), results.runs.end(), record.run.index,
                                   [](const RunRecord& r, std::size_t index) { return r.run.index < index; });
  results.runs.insert(at, std::move(record));
}

void write_tables(const SweepResults& results, const fs::path& dir) {
  write_output_file(dir / "results.csv", results_csv(results), "sweep results");
  write_output_file(dir / "sweep.json", to_json(results).dump(2) + "\n", "sweep results");
}

}  // namespace

void write_sweep_outputs(const SweepResults& results, const fs::path& dir) {
  write_tables(results, dir);
  write_output_file(dir / "sweep.html", sweep_html(results), "sweep page");
}

SweepOutcome run_sweep(const SweepSpec& spec, const RunnerOptions& options) {
  spec.validate();
  options.validate();
  const auto start = Clock::now();
  const fs::path& out = options.out_dir;
  std::error_code ec;
  fs::create_directories(out / "runs", ec);
  if (ec) throw InputError(fmt::format("cannot create the sweep directory {}: {}", out.string(), ec.message()));

  SweepOutcome outcome;
  SweepResults& results = outcome.results;
  results = SweepResults::for_spec(spec);
  results.shards = {options.shard.to_string()};
  if (fs::exists(out / "sweep.json")) {
    const SweepResults previous = load_results(out / "sweep.json");
    if (previous.base_fingerprint != results.base_fingerprint) {
      throw InputError(fmt::format("{} holds runs of another base scenario or duration ({}, fingerprint {}; this sweep's is {})",
                                   out.string(), previous.sweep_file, previous.base_fingerprint, results.base_fingerprint),
                       std::nullopt, "use another --out directory, or delete the old one");
    }
  }
  const double timeout_s = options.timeout_s.value_or(spec.timeout_s);

  // Resume: runs with a complete summary.json are taken as they are.
  std::vector<RunSpec> pending;
  SweepProgress& progress = outcome.progress;
  for (const RunSpec& run : expand_runs(spec)) {
    if (!options.shard.contains(run.index)) continue;
    const fs::path dir = out / "runs" / run.id;
    RunRecord record;
    record.run = run;
    record.parameters = spec.sets[run.set_index].values;
    record.log = (fs::path("runs") / run.id / "log.txt").string();
    if (const auto summary = read_json(dir / "summary.json"); summary && read_summary_metrics(*summary, record)) {
      record.status = RunStatus::kOk;
      record.resumed = true;
      insert_sorted(results, std::move(record));
      ++progress.resumed;
    } else {
      pending.push_back(run);
    }
  }
  progress.total = pending.size();
  write_tables(results, out);
  const auto report = [&] {
    progress.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
    if (options.on_progress) options.on_progress(progress);
  };
  report();

  std::vector<Worker> running;
  std::size_t next = 0;
  const auto finish = [&](Worker& w, int status) {
    RunRecord& rec = w.record;
    const double wall = std::chrono::duration<double>(Clock::now() - w.started).count();
    fs::remove(w.dir / "worker.pid", ec);
    if (w.timed_out) {
      rec.status = RunStatus::kFailed;
      rec.reason = fmt::format("timeout after {} s (worker killed)", timeout_s);
    } else if (WIFSIGNALED(status)) {
      rec.status = RunStatus::kFailed;
      rec.reason = signal_text(WTERMSIG(status));
    } else if (WIFEXITED(status) && WEXITSTATUS(status) != 0) {
      rec.status = RunStatus::kFailed;
      const std::string last = last_log_line(w.dir / "log.txt");
      rec.reason = fmt::format("exit status {}{}{}", WEXITSTATUS(status), last.empty() ? "" : ": ", last);
    } else if (const auto summary = read_json(w.dir / "summary.json"); summary && read_summary_metrics(*summary, rec)) {
      rec.status = RunStatus::kOk;
    } else {
      rec.status = RunStatus::kFailed;
      rec.reason = "the worker exited 0 but wrote no complete summary.json";
    }
    rec.metrics["wall_time_s"] = wall;
    ++progress.done;
    if (rec.status == RunStatus::kFailed) ++progress.failed;
    if (options.on_run_finished) options.on_run_finished(rec);
    insert_sorted(results, std::move(rec));
    write_tables(results, out);
  };

  while (next < pending.size() || !running.empty()) {
    if (options.interrupted != nullptr && *options.interrupted != 0) {
      for (auto& w : running) ::kill(-w.pid, SIGKILL);
      for (auto& w : running) {
        int status = 0;
        ::waitpid(w.pid, &status, 0);
        fs::remove(w.dir / "worker.pid", ec);
      }
      running.clear();
      outcome.interrupted = true;
      break;
    }
    bool changed = false;
    for (auto it = running.begin(); it != running.end();) {
      int status = 0;
      const pid_t r = ::waitpid(it->pid, &status, WNOHANG);
      if (r == 0 && timeout_s > 0.0 && !it->timed_out &&
          std::chrono::duration<double>(Clock::now() - it->started).count() > timeout_s) {
        it->timed_out = true;
        ::kill(-it->pid, SIGKILL);  // the whole process group: the worker and anything it started
        ::waitpid(it->pid, &status, 0);
        finish(*it, status);
        it = running.erase(it);
        changed = true;
      } else if (r == it->pid || r < 0) {
        if (r < 0) status = 0xff00;  // lost the child (cannot happen unless someone reaped it): exit status 255
        finish(*it, status);
        it = running.erase(it);
        changed = true;
      } else {
        ++it;
      }
    }
    while (running.size() < options.jobs && next < pending.size()) {
      const RunSpec& run = pending[next++];
      Worker w;
      w.dir = out / "runs" / run.id;
      fs::create_directories(w.dir);
      fs::remove(w.dir / "summary.json", ec);  // an incomplete one from an earlier attempt
      w.record.run = run;
      w.record.parameters = spec.sets[run.set_index].values;
      w.record.log = (fs::path("runs") / run.id / "log.txt").string();
      w.started = Clock::now();
      w.pid = spawn(worker_args(spec, options, run, w.dir), w.dir / "log.txt");
      write_output_file(w.dir / "worker.pid", std::to_string(w.pid) + "\n", "worker pid file");
      running.push_back(std::move(w));
      changed = true;
    }
    progress.running = running.size();
    if (changed) report();
    else std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  progress.running = 0;
  report();
  write_sweep_outputs(results, out);
  return outcome;
}

}  // namespace vtb::experiment
