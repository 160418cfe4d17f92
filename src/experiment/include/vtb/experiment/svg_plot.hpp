#pragma once
// Small, dependency-free SVG charts for the self-contained HTML reports (report.html, sweep.html):
// x-y axes with "nice" ticks, line series, scatter series, shaded x-intervals and a legend.
// Output is a standalone <svg> element (inline in HTML, or a file of its own).
//
//   SvgPlot plot({.title = "position error", .x_label = "t [s]", .y_label = "error [m]"});
//   plot.line("Visual GPS", xs, ys, "#d62728");
//   std::string svg = plot.render();

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "vtb/core/xml_escape.hpp"  // xml_escape, for the pages that hold the plots

namespace vtb::experiment {

struct SvgPlotOptions {
  std::string title{};   ///< above the plot area (empty: none)
  std::string x_label{}; ///< below the x axis, with the unit, e.g. "x [m]"
  std::string y_label{}; ///< left of the y axis
  int width_px = 720;    ///< whole figure
  int height_px = 360;
  bool equal_aspect = false;  ///< one metre on x is one metre on y (maps); the ranges grow to fit
  bool y_from_zero = false;   ///< include y = 0 in the range (errors, counts)
  std::optional<double> x_min{}, x_max{}, y_min{}, y_max{};  ///< fixed range (else from the data)
};

/// About `target` "nice" tick values (1, 2, 5 x 10^k steps) covering [low, high]; a single value
/// for an empty range, none for a non-finite one.
[[nodiscard]] std::vector<double> nice_ticks(double low, double high, int target = 5);

class SvgPlot {
 public:
  explicit SvgPlot(SvgPlotOptions options);

  /// A polyline; non-finite points break the line. Long series are thinned to `max_points`
  /// (keeping every k-th point and the last).
  void line(std::string name, std::span<const double> x, std::span<const double> y, std::string color,
            double width_px = 1.5, bool dashed = false);
  /// Markers (circles of radius r_px). `sizes`, if given, sets each marker's radius in data units
  /// of x (maps: landmark diameters); markers never get smaller than r_px.
  void scatter(std::string name, std::span<const double> x, std::span<const double> y, std::string color,
               double r_px = 2.5, std::span<const double> sizes_data = {}, bool hollow = false);
  /// A shaded band over [x0, x1] across the whole plot height (e.g. "global search" periods).
  void band(double x0, double x1, std::string color, double opacity = 0.15, std::string name = {});
  /// A raster image (e.g. a data: URI of a PNG) covering the data rectangle [x0, x1] x [y0, y1],
  /// drawn below everything else; it counts for the axis ranges.
  void image(std::string href, double x0, double y0, double x1, double y1, double opacity = 1.0);
  /// A horizontal reference line (e.g. a target).
  void hline(std::string name, double y, std::string color);
  /// A marker drawn in the legend as "best" (a star) at one point.
  void highlight(std::string name, double x, double y, std::string color);

  /// Fixes the data range shown (as SvgPlotOptions' x_min ... y_max).
  void set_range(double x_min, double x_max, double y_min, double y_max);

  [[nodiscard]] bool empty() const;
  /// The <svg> element. With no finite data, a plot with a "no data" note.
  [[nodiscard]] std::string render() const;

 private:
  struct Series {
    enum class Kind { image, line, scatter, band, hline, highlight } kind;
    std::string name, color;  // image: color holds the href
    std::vector<double> x, y, size;
    double width = 1.5;
    bool dashed = false, hollow = false;
    double opacity = 1.0;
  };
  SvgPlotOptions options_;
  std::vector<Series> series_;
};

}  // namespace vtb::experiment
