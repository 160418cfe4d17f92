#pragma once
// Progress display for long runs: a one-line bar on a terminal, plain lines otherwise.
//   run mars-traverse: 40% (48.0 of 120.0 sim s), rtf 52x, eta 2 s
//   run mars-traverse: done (120.0 of 120.0 sim s) in 2.31 s, rtf 52x

#include <cstdio>
#include <string>

namespace vtb::app {

class Progress {
 public:
  /// `total` in `unit` ("sim s", "runs"); `counts`: done and total are whole numbers (runs) and
  /// print without decimals.
  Progress(std::string label, double total, std::string unit, std::FILE* stream = stderr, bool counts = false);
  /// done: how far; wall_seconds: elapsed; detail: extra text (e.g. "rtf 52x").
  void update(double done, double wall_seconds, const std::string& detail = {});
  /// Ends the bar line (terminal) or prints a final line.
  void finish(double done, double wall_seconds, const std::string& detail = {});

 private:
  [[nodiscard]] std::string amount(double done, const char* between) const;

  std::string label_;
  double total_;
  std::string unit_;
  std::FILE* stream_;
  bool terminal_;
  bool counts_;
  double last_plain_wall_ = -1e9;
  int last_plain_percent_ = -1;
};

}  // namespace vtb::app
