#include "vtb/experiment/svg_plot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>

namespace vtb::experiment {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::size_t kMaxLinePoints = 4000;

std::string fmt_tick(double v, double step) {
  if (v == 0.0) return "0";
  const double a = std::abs(v);
  if (a >= 1e5 || a < 1e-3) return fmt::format("{:.3g}", v);
  const int decimals = step >= 1.0 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  return fmt::format("{:.{}f}", v, std::clamp(decimals, 0, 6));
}

struct Range {
  double lo = kInf, hi = -kInf;
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  [[nodiscard]] bool valid() const { return lo <= hi; }
  void pad() {
    if (!valid()) {
      lo = 0.0;
      hi = 1.0;
    } else if (hi - lo < 1e-12) {
      const double d = std::max(std::abs(lo) * 0.05, 0.5);
      lo -= d;
      hi += d;
    } else {
      const double d = 0.04 * (hi - lo);
      lo -= d;
      hi += d;
    }
  }
};

}  // namespace

std::vector<double> nice_ticks(double low, double high, int target) {
  if (!std::isfinite(low) || !std::isfinite(high)) return {};
  if (!(high > low)) return {low};
  const double raw = (high - low) / std::max(1, target);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double fraction = raw / magnitude;
  const double step = (fraction <= 1.0 ? 1.0 : fraction <= 2.0 ? 2.0 : fraction <= 5.0 ? 5.0 : 10.0) * magnitude;
  std::vector<double> ticks;
  // k * step, not repeated addition: no accumulated rounding over many ticks.
  for (double k = std::ceil(low / step - 1e-9); k * step <= high + step * 1e-9; k += 1.0) {
    const double t = k * step;
    ticks.push_back(std::abs(t) < step * 1e-9 ? 0.0 : t);
  }
  return ticks;
}

SvgPlot::SvgPlot(SvgPlotOptions options) : options_(std::move(options)) {}

void SvgPlot::line(std::string name, std::span<const double> x, std::span<const double> y, std::string color,
                   double width_px, bool dashed) {
  Series s{Series::Kind::line, std::move(name), std::move(color), {}, {}, {}, width_px, dashed, false, 1.0};
  const std::size_t n = std::min(x.size(), y.size());
  const std::size_t stride = n > kMaxLinePoints ? (n + kMaxLinePoints - 1) / kMaxLinePoints : 1;
  for (std::size_t i = 0; i < n; i += stride) {
    s.x.push_back(x[i]);
    s.y.push_back(y[i]);
  }
  if (n > 0 && (n - 1) % stride != 0) {
    s.x.push_back(x[n - 1]);
    s.y.push_back(y[n - 1]);
  }
  series_.push_back(std::move(s));
}

void SvgPlot::scatter(std::string name, std::span<const double> x, std::span<const double> y, std::string color,
                      double r_px, std::span<const double> sizes_data, bool hollow) {
  Series s{Series::Kind::scatter, std::move(name), std::move(color), {}, {}, {}, r_px, false, hollow, 1.0};
  const std::size_t n = std::min(x.size(), y.size());
  s.x.assign(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(n));
  s.y.assign(y.begin(), y.begin() + static_cast<std::ptrdiff_t>(n));
  if (sizes_data.size() >= n) s.size.assign(sizes_data.begin(), sizes_data.begin() + static_cast<std::ptrdiff_t>(n));
  series_.push_back(std::move(s));
}

void SvgPlot::band(double x0, double x1, std::string color, double opacity, std::string name) {
  series_.push_back(Series{Series::Kind::band, std::move(name), std::move(color), {x0, x1}, {}, {}, 0.0, false, false,
                           opacity});
}

void SvgPlot::image(std::string href, double x0, double y0, double x1, double y1, double opacity) {
  series_.insert(series_.begin(), Series{Series::Kind::image, {}, std::move(href), {x0, x1}, {y0, y1}, {}, 0.0, false,
                                         false, opacity});
}

void SvgPlot::hline(std::string name, double y, std::string color) {
  series_.push_back(Series{Series::Kind::hline, std::move(name), std::move(color), {}, {y}, {}, 1.0, true, false, 1.0});
}

void SvgPlot::highlight(std::string name, double x, double y, std::string color) {
  series_.push_back(
      Series{Series::Kind::highlight, std::move(name), std::move(color), {x}, {y}, {}, 6.0, false, false, 1.0});
}

void SvgPlot::set_range(double x_min, double x_max, double y_min, double y_max) {
  options_.x_min = x_min;
  options_.x_max = x_max;
  options_.y_min = y_min;
  options_.y_max = y_max;
}

bool SvgPlot::empty() const {
  return std::none_of(series_.begin(), series_.end(), [](const Series& s) {
    if (s.kind == Series::Kind::band || s.kind == Series::Kind::hline || s.kind == Series::Kind::image) return false;
    for (std::size_t i = 0; i < s.x.size(); ++i)
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) return true;
    return false;
  });
}

std::string SvgPlot::render() const {
  const double W = options_.width_px, H = options_.height_px;
  // Legend entries (named series) go in one row under the title.
  std::vector<const Series*> legend;
  for (const auto& s : series_)
    if (!s.name.empty()) legend.push_back(&s);
  const double left = 66.0, right = 16.0, bottom = 46.0;
  // Legend layout: entries left to right, wrapping to a new row at the right edge.
  const auto entry_width = [](const Series* s) { return 28.0 + 6.5 * static_cast<double>(s->name.size()); };
  std::vector<std::pair<double, int>> legend_pos;  // x, row
  {
    double x = left;
    int row = 0;
    for (const Series* s : legend) {
      if (x > left && x + entry_width(s) > W - right) {
        x = left;
        ++row;
      }
      legend_pos.emplace_back(x, row);
      x += entry_width(s);
    }
  }
  const int legend_rows = legend_pos.empty() ? 0 : legend_pos.back().second + 1;
  const double legend_top = options_.title.empty() ? 12.0 : 30.0;
  const double top = legend_top + 18.0 * legend_rows + (legend_rows ? 2.0 : 0.0);
  const double pw = std::max(W - left - right, 10.0), ph = std::max(H - top - bottom, 10.0);

  Range rx, ry;
  for (const auto& s : series_) {
    switch (s.kind) {
      case Series::Kind::band: break;
      case Series::Kind::hline: ry.add(s.y[0]); break;
      default:
        for (std::size_t i = 0; i < s.x.size(); ++i) {
          if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
          rx.add(s.x[i]);
          ry.add(s.y[i]);
        }
    }
  }
  const bool no_data = empty();
  if (options_.y_from_zero) ry.add(0.0);
  rx.pad();
  ry.pad();
  if (options_.y_from_zero && ry.lo < 0.0 && ry.lo > -1e300) {
    // keep zero at the axis when all data are non-negative
    bool any_negative = false;
    for (const auto& s : series_)
      for (const double v : s.y) any_negative = any_negative || v < 0.0;
    if (!any_negative) ry.lo = 0.0;
  }
  if (options_.x_min) rx.lo = *options_.x_min;
  if (options_.x_max) rx.hi = *options_.x_max;
  if (options_.y_min) ry.lo = *options_.y_min;
  if (options_.y_max) ry.hi = *options_.y_max;
  if (options_.equal_aspect) {
    const double sx = (rx.hi - rx.lo) / pw, sy = (ry.hi - ry.lo) / ph;
    const double s = std::max(sx, sy);
    const double cx = 0.5 * (rx.lo + rx.hi), cy = 0.5 * (ry.lo + ry.hi);
    rx.lo = cx - 0.5 * s * pw;
    rx.hi = cx + 0.5 * s * pw;
    ry.lo = cy - 0.5 * s * ph;
    ry.hi = cy + 0.5 * s * ph;
  }
  const auto X = [&](double v) { return left + (v - rx.lo) / (rx.hi - rx.lo) * pw; };
  const auto Y = [&](double v) { return top + ph - (v - ry.lo) / (ry.hi - ry.lo) * ph; };
  const double px_per_unit = pw / (rx.hi - rx.lo);

  std::string out;
  out.reserve(4096);
  out += fmt::format(
      R"(<svg xmlns="http://www.w3.org/2000/svg" class="vtb-plot" width="{:.0f}" height="{:.0f}" viewBox="0 0 {:.0f} {:.0f}" font-family="sans-serif" font-size="11">)",
      W, H, W, H);
  out += fmt::format(R"(<rect x="0" y="0" width="{:.0f}" height="{:.0f}" fill="#ffffff"/>)", W, H);
  if (!options_.title.empty())
    out += fmt::format(R"(<text x="{:.1f}" y="18" font-size="13" font-weight="bold">{}</text>)", left,
                       xml_escape(options_.title));
  // Legend.
  for (std::size_t li = 0; li < legend.size(); ++li) {
    const Series* s = legend[li];
    const double lx = legend_pos[li].first;
    const double ly = legend_top + 12.0 + 18.0 * legend_pos[li].second;
    switch (s->kind) {
      case Series::Kind::line:
      case Series::Kind::hline:
        out += fmt::format(R"(<line x1="{:.1f}" y1="{:.1f}" x2="{:.1f}" y2="{:.1f}" stroke="{}" stroke-width="2"{}/>)",
                           lx, ly - 4, lx + 16, ly - 4, s->color, s->dashed ? R"( stroke-dasharray="4 3")" : "");
        break;
      case Series::Kind::band:
        out += fmt::format(R"(<rect x="{:.1f}" y="{:.1f}" width="16" height="9" fill="{}" fill-opacity="{:.2f}"/>)", lx,
                           ly - 9, s->color, std::max(s->opacity, 0.3));
        break;
      default:
        out += fmt::format(R"(<circle cx="{:.1f}" cy="{:.1f}" r="4" fill="{}"/>)", lx + 8, ly - 4,
                           s->hollow ? "none" : s->color);
        if (s->hollow) out += fmt::format(R"(<circle cx="{:.1f}" cy="{:.1f}" r="4" fill="none" stroke="{}"/>)", lx + 8, ly - 4, s->color);
    }
    out += fmt::format(R"(<text x="{:.1f}" y="{:.1f}">{}</text>)", lx + 20, ly, xml_escape(s->name));
  }
  // Frame, grid and ticks.
  out += fmt::format(R"(<g class="axes"><rect x="{:.1f}" y="{:.1f}" width="{:.1f}" height="{:.1f}" fill="#fafafa" stroke="#888"/>)",
                     left, top, pw, ph);
  const auto xt = nice_ticks(rx.lo, rx.hi, std::max(2, static_cast<int>(pw / 90)));
  const auto yt = nice_ticks(ry.lo, ry.hi, std::max(2, static_cast<int>(ph / 50)));
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1.0, ystep = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  for (const double v : xt) {
    out += fmt::format(R"(<line x1="{0:.1f}" y1="{1:.1f}" x2="{0:.1f}" y2="{2:.1f}" stroke="#e3e3e3"/>)", X(v), top, top + ph);
    out += fmt::format(R"(<text x="{:.1f}" y="{:.1f}" text-anchor="middle">{}</text>)", X(v), top + ph + 14,
                       fmt_tick(v, xstep));
  }
  for (const double v : yt) {
    out += fmt::format(R"(<line x1="{1:.1f}" y1="{0:.1f}" x2="{2:.1f}" y2="{0:.1f}" stroke="#e3e3e3"/>)", Y(v), left, left + pw);
    out += fmt::format(R"(<text x="{:.1f}" y="{:.1f}" text-anchor="end">{}</text>)", left - 5, Y(v) + 4,
                       fmt_tick(v, ystep));
  }
  if (!options_.x_label.empty())
    out += fmt::format(R"(<text x="{:.1f}" y="{:.1f}" text-anchor="middle">{}</text>)", left + pw / 2, H - 8,
                       xml_escape(options_.x_label));
  if (!options_.y_label.empty())
    out += fmt::format(R"svg(<text transform="translate(14 {:.1f}) rotate(-90)" text-anchor="middle">{}</text>)svg",
                       top + ph / 2, xml_escape(options_.y_label));
  out += "</g>";
  // Clip ids must be unique within one HTML page; a process-wide counter keeps them deterministic.
  static std::atomic<unsigned> next_clip_id{0};
  const unsigned clip_id = next_clip_id++;
  out += fmt::format(R"(<defs><clipPath id="vtbclip{0}"><rect x="{1:.1f}" y="{2:.1f}" width="{3:.1f}" height="{4:.1f}"/></clipPath></defs>)",
                     clip_id, left, top, pw, ph);
  out += fmt::format(R"svg(<g clip-path="url(#vtbclip{})">)svg", clip_id);
  for (const auto& s : series_) {
    switch (s.kind) {
      case Series::Kind::image: {
        const double x0 = X(std::min(s.x[0], s.x[1])), x1 = X(std::max(s.x[0], s.x[1]));
        const double y0 = Y(std::max(s.y[0], s.y[1])), y1 = Y(std::min(s.y[0], s.y[1]));
        out += fmt::format(R"(<image x="{:.1f}" y="{:.1f}" width="{:.1f}" height="{:.1f}" preserveAspectRatio="none" opacity="{:.2f}" href="{}"/>)",
                           x0, y0, x1 - x0, y1 - y0, s.opacity, xml_escape(s.color));
        break;
      }
      case Series::Kind::band: {
        const double x0 = std::clamp(X(s.x[0]), left, left + pw), x1 = std::clamp(X(s.x[1]), left, left + pw);
        if (x1 > x0)
          out += fmt::format(R"(<rect x="{:.1f}" y="{:.1f}" width="{:.1f}" height="{:.1f}" fill="{}" fill-opacity="{:.2f}"/>)",
                             x0, top, x1 - x0, ph, s.color, s.opacity);
        break;
      }
      case Series::Kind::hline:
        out += fmt::format(R"(<line x1="{0:.1f}" y1="{2:.1f}" x2="{1:.1f}" y2="{2:.1f}" stroke="{3}" stroke-dasharray="5 4"/>)",
                           left, left + pw, Y(s.y[0]), s.color);
        break;
      case Series::Kind::line: {
        std::string points;
        const auto flush = [&] {
          if (!points.empty())
            out += fmt::format(R"(<polyline class="series" fill="none" stroke="{}" stroke-width="{:.1f}"{} points="{}"/>)",
                               s.color, s.width, s.dashed ? R"( stroke-dasharray="5 3")" : "", points);
          points.clear();
        };
        for (std::size_t i = 0; i < s.x.size(); ++i) {
          if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
            flush();
            continue;
          }
          points += fmt::format("{:.1f},{:.1f} ", X(s.x[i]), Y(s.y[i]));
        }
        flush();
        break;
      }
      case Series::Kind::scatter: {
        out += fmt::format(R"(<g class="series" fill="{}" stroke="{}">)", s.hollow ? "none" : s.color, s.color);
        for (std::size_t i = 0; i < s.x.size(); ++i) {
          if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
          double r = s.width;
          if (!s.size.empty() && std::isfinite(s.size[i])) r = std::max(r, 0.5 * s.size[i] * px_per_unit);
          out += fmt::format(R"(<circle cx="{:.1f}" cy="{:.1f}" r="{:.1f}"/>)", X(s.x[i]), Y(s.y[i]), r);
        }
        out += "</g>";
        break;
      }
      case Series::Kind::highlight: {
        const double cx = X(s.x[0]), cy = Y(s.y[0]), r = s.width;
        std::string pts;
        for (int k = 0; k < 10; ++k) {
          const double a = -std::numbers::pi / 2 + k * std::numbers::pi / 5;
          const double rr = k % 2 == 0 ? r * 1.6 : r * 0.7;
          pts += fmt::format("{:.1f},{:.1f} ", cx + rr * std::cos(a), cy + rr * std::sin(a));
        }
        out += fmt::format(R"(<polygon class="series best" points="{}" fill="{}" stroke="#000" stroke-width="0.6"/>)",
                           pts, s.color);
        break;
      }
    }
  }
  out += "</g>";
  if (no_data)
    out += fmt::format(R"(<text x="{:.1f}" y="{:.1f}" text-anchor="middle" fill="#888">no data</text>)", left + pw / 2,
                       top + ph / 2);
  out += "</svg>";
  return out;
}

}  // namespace vtb::experiment
