#pragma once
// The scheduler: a discrete-event loop over sim time. In each instant, periodic components that
// are due run at their rates (phase-shifted), and components whose trigger inputs got fresh data
// run after their producers, all in the board's fixed order; so a run is deterministic. With a
// real-time factor f > 0 the same loop waits so that sim time advances f times as fast as wall
// time (1.0 = wall clock, for hybrid testbeds with real sensors).

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include "vtb/board/board.hpp"

namespace vtb {

struct SchedulerOptions {
  TimeNs start_time = 0;           ///< sim time of the first instant (ns)
  TimeNs duration = kNsPerSecond;  ///< run until start_time + duration (inclusive)
  double realtime_factor = 0.0;    ///< 0: as fast as possible; f > 0: sim time = f × wall time
  /// Called now and then (about every `progress_interval` of wall time) and once at the end.
  std::function<void(TimeNs sim_time, double wall_seconds)> progress;
  std::chrono::milliseconds progress_interval{200};
  void validate() const;
};

struct RunSummary {
  TimeNs sim_time = 0;       ///< sim time covered (last instant - start)
  double wall_seconds = 0.0; ///< wall time of the loop
  std::uint64_t instants = 0;
  std::uint64_t runs = 0;    ///< tick + react calls
  std::string stopped_by;    ///< "" (duration reached) or "component: reason"
  [[nodiscard]] double real_time_factor() const;
};

class Scheduler {
 public:
  Scheduler(Board& board, SchedulerOptions options);
  /// Runs the loop: start() on every component, the instants, stop() on every component (also
  /// when a component throws; the exception is then rethrown as RuntimeError naming it).
  RunSummary run();

 private:
  Board& board_;
  SchedulerOptions options_;
};

}  // namespace vtb
