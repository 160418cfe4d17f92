#include "vtb/board/scheduler.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <queue>
#include <thread>

#include "vtb/core/error.hpp"

namespace vtb {

void SchedulerOptions::validate() const {
  if (duration < 0) throw InputError("the run duration must not be negative");
  if (!(realtime_factor >= 0.0) || !std::isfinite(realtime_factor)) {
    throw InputError("the real-time factor must be >= 0 (0 = as fast as possible)");
  }
}

double RunSummary::real_time_factor() const {
  return wall_seconds > 0.0 ? ns_to_seconds(sim_time) / wall_seconds : 0.0;
}

Scheduler::Scheduler(Board& board, SchedulerOptions options) : board_(board), options_(std::move(options)) {
  options_.validate();
}

namespace {

struct Periodic {
  std::size_t order_index;  // position in board.order()
  double rate_hz;
  TimeNs phase;
  std::uint64_t k = 0;  // runs so far
  [[nodiscard]] TimeNs next(TimeNs start) const {
    return start + phase + static_cast<TimeNs>(std::llround(static_cast<double>(k) * 1e9 / rate_hz));
  }
};

using Clock = std::chrono::steady_clock;

}  // namespace

RunSummary Scheduler::run() {
  const auto& order = board_.order();
  const TimeNs start = options_.start_time;
  const TimeNs end = start + options_.duration;

  std::vector<Periodic> periodic;
  for (std::size_t i = 0; i < order.size(); ++i) {
    if (order[i]->periodic() && order[i]->enabled()) {
      periodic.push_back(Periodic{i, order[i]->rate_hz(), order[i]->phase_ns()});
    }
  }
  // Min-heap of (next time, index into `periodic`): ties resolve by board order.
  using Entry = std::pair<TimeNs, std::size_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> due_queue;
  for (std::size_t p = 0; p < periodic.size(); ++p) due_queue.emplace(periodic[p].next(start), p);

  // The scheduled changes in time order (ties in file order), by index: a schedule may be large.
  const std::vector<ScheduledChange>& schedule = board_.scenario().schedule;
  std::vector<std::size_t> changes(schedule.size());
  for (std::size_t k = 0; k < changes.size(); ++k) changes[k] = k;
  std::stable_sort(changes.begin(), changes.end(),
                   [&](std::size_t a, std::size_t b) { return schedule[a].at < schedule[b].at; });
  std::size_t next_change = 0;

  // Requested wakeups: (time, position in the order).
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> wake_queue;
  std::vector<char> woken(order.size(), 0);
  auto collect_wakeups = [&](std::size_t i, TimeNs after) {
    for (TimeNs at : order[i]->take_wakeups()) wake_queue.emplace(std::max(at, after + 1), i);
  };

  std::vector<char> due(order.size(), 0);
  RunSummary summary;
  const auto wall_start = Clock::now();
  auto last_progress = wall_start;
  auto wall_seconds = [&] { return std::chrono::duration<double>(Clock::now() - wall_start).count(); };

  std::size_t started = 0;
  auto stop_all = [&] {
    for (std::size_t i = 0; i < started; ++i) order[i]->stop();
  };

  TimeNs now = start;
  try {
    for (; started < order.size(); ++started) {
      order[started]->start(start);
      collect_wakeups(started, start - 1);
    }

    for (;;) {
      // The next instant: the earliest periodic run or scheduled change (or a trigger cascade
      // that a start() published into, handled in the first instant).
      TimeNs t = kTimeMax;
      if (!due_queue.empty()) t = due_queue.top().first;
      if (!wake_queue.empty()) t = std::min(t, wake_queue.top().first);
      if (next_change < changes.size()) t = std::min(t, start + schedule[changes[next_change]].at);
      if (summary.instants == 0) t = std::min(t, start);
      if (t > end || t == kTimeMax) break;
      now = t;

      if (options_.realtime_factor > 0.0) {
        const auto target = wall_start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                                             ns_to_seconds(t - start) / options_.realtime_factor));
        std::this_thread::sleep_until(target);
      }

      for (; next_change < changes.size() && start + schedule[changes[next_change]].at == t; ++next_change) {
        const ScheduledChange& change = schedule[changes[next_change]];
        try {
          board_.set_param(change.component, change.param, change.value, t);
        } catch (const InputError& e) {
          throw e.located(change.where(board_.scenario().path));
        }
      }
      while (!due_queue.empty() && due_queue.top().first == t) {
        const std::size_t p = due_queue.top().second;
        due_queue.pop();
        due[periodic[p].order_index] = 1;
        ++periodic[p].k;
        due_queue.emplace(periodic[p].next(start), p);
      }

      while (!wake_queue.empty() && wake_queue.top().first == t) {
        woken[wake_queue.top().second] = 1;
        wake_queue.pop();
      }

      for (std::size_t i = 0; i < order.size(); ++i) {
        Component& c = *order[i];
        const bool is_due = due[i] != 0;
        const bool is_triggered = c.triggered() || woken[i] != 0;
        if (!is_due && !is_triggered) continue;
        due[i] = 0;
        woken[i] = 0;
        c.clear_triggered();
        if (!c.enabled()) {
          if (c.has_bypass()) c.run_bypass();
          continue;
        }
        const auto t0 = Clock::now();
        try {
          if (is_due) {
            c.tick(t);
            ++c.stats().ticks;
          } else {
            c.react(t);
            ++c.stats().reactions;
          }
        } catch (const InputError& e) {
          // Bad input met while running (a corrupt recording a playback reads, a map a
          // component loads late) stays bad input: exit status 2, not a failure of the run.
          throw InputError(fmt::format("component '{}' ({}) at t = {:.6f} s: {}", c.name(), c.type(),
                                       ns_to_seconds(t - start), e.message()),
                           e.where(), e.suggestion());
        } catch (const std::exception& e) {
          throw RuntimeError(fmt::format("component '{}' ({}) failed at t = {:.6f} s: {}", c.name(), c.type(),
                                         ns_to_seconds(t - start), e.what()));
        }
        c.stats().time_ns += std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
        ++summary.runs;
        collect_wakeups(i, t);
      }
      ++summary.instants;

      if (const Component* requester = board_.stop_requester()) {
        summary.stopped_by = requester->name() + ": " + requester->stop_reason();
        break;
      }
      if (options_.progress && (summary.instants & 63U) == 0) {
        const auto wall_now = Clock::now();
        if (wall_now - last_progress >= options_.progress_interval) {
          last_progress = wall_now;
          options_.progress(now - start, wall_seconds());
        }
      }
    }
  } catch (...) {
    stop_all();
    throw;
  }
  stop_all();
  summary.sim_time = summary.stopped_by.empty() ? options_.duration : now - start;
  summary.wall_seconds = wall_seconds();
  return summary;
}

}  // namespace vtb
