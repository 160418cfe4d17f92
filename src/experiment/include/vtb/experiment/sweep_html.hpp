#pragma once
// sweep.html: a self-contained page (no scripts, no external files) that ranks a sweep's parameter
// sets and plots every metric against every varied parameter as SVG drawn here.

#include <string>
#include <vector>

#include "vtb/experiment/sweep_results.hpp"

namespace vtb::experiment {

struct ScatterPoint {
  double x = 0.0;
  double y = 0.0;
  bool highlight = false;  ///< drawn in the accent colour (the best parameter set)
  std::string tooltip;     ///< an SVG <title>
};

struct ScatterPlot {
  std::string title;
  std::string x_label;
  std::string y_label;
  /// Non-empty: x is categorical and point x values index these labels.
  std::vector<std::string> x_categories;
  std::vector<ScatterPoint> points;
};

/// An SVG scatter plot with axes, ticks, tick labels and axis labels.
[[nodiscard]] std::string scatter_svg(const ScatterPlot& plot);

/// The whole page.
[[nodiscard]] std::string sweep_html(const SweepResults& results);

}  // namespace vtb::experiment
