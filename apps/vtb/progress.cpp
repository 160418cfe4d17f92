#include "progress.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace vtb::app {

Progress::Progress(std::string label, double total, std::string unit, std::FILE* stream, bool counts)
    : label_(std::move(label)),
      total_(total),
      unit_(std::move(unit)),
      stream_(stream),
      terminal_(isatty(fileno(stream)) != 0),
      counts_(counts) {}

namespace {
std::string eta_text(double done, double total, double wall) {
  if (done <= 0.0 || wall <= 0.0) return "--";
  const double remaining = wall * (total - done) / done;
  if (remaining < 60.0) return fmt::format("{:.0f} s", remaining);
  return fmt::format("{:.0f} min {:02.0f} s", std::floor(remaining / 60.0), std::fmod(remaining, 60.0));
}
std::string with_detail(const std::string& detail) { return detail.empty() ? std::string() : ", " + detail; }
}  // namespace

std::string Progress::amount(double done, const char* between) const {
  const int decimals = counts_ ? 0 : 1;
  return fmt::format("{:.{}f}{}{:.{}f} {}", done, decimals, between, total_, decimals, unit_);
}

void Progress::update(double done, double wall_seconds, const std::string& detail) {
  const double fraction = total_ > 0.0 ? std::clamp(done / total_, 0.0, 1.0) : 1.0;
  const int percent = static_cast<int>(fraction * 100.0);
  if (terminal_) {
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(fraction * kWidth);
    fmt::print(stream_, "\r{} [{}{}] {:3d}%  {}  {}  ETA {}\033[K", label_, std::string(filled, '#'),
               std::string(kWidth - filled, '.'), percent, amount(done, "/"), detail, eta_text(done, total_, wall_seconds));
    std::fflush(stream_);
    return;
  }
  // Plain lines: at most every 10 % or 5 s of wall time.
  if (percent / 10 == last_plain_percent_ / 10 && wall_seconds - last_plain_wall_ < 5.0) return;
  last_plain_percent_ = percent;
  last_plain_wall_ = wall_seconds;
  fmt::print(stream_, "{}: {:3d}% ({}){}, eta {}\n", label_, percent, amount(done, " of "), with_detail(detail),
             eta_text(done, total_, wall_seconds));
  std::fflush(stream_);
}

void Progress::finish(double done, double wall_seconds, const std::string& detail) {
  if (terminal_) {
    update(done, wall_seconds, detail);
    fmt::print(stream_, "\n");
  } else {
    fmt::print(stream_, "{}: done ({}) in {:.2f} s{}\n", label_, amount(done, " of "), wall_seconds, with_detail(detail));
  }
  std::fflush(stream_);
}

}  // namespace vtb::app
