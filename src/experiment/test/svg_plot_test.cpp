#include "vtb/experiment/svg_plot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <regex>
#include <vector>

namespace vtb::experiment {
namespace {

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++n;
  return n;
}

TEST(NiceTicks, StepsOfOneTwoFive) {
  EXPECT_EQ(nice_ticks(0.0, 10.0, 5), (std::vector<double>{0, 2, 4, 6, 8, 10}));
  EXPECT_EQ(nice_ticks(-1.0, 1.0, 4), (std::vector<double>{-1.0, -0.5, 0.0, 0.5, 1.0}));
  const auto t = nice_ticks(0.013, 0.087, 4);
  ASSERT_FALSE(t.empty());
  EXPECT_NEAR(t[1] - t[0], 0.02, 1e-12);
  EXPECT_GE(t.front(), 0.013);
  EXPECT_LE(t.back(), 0.087);
  EXPECT_EQ(nice_ticks(1.0, 1.0), (std::vector<double>{1.0}));
  EXPECT_TRUE(nice_ticks(0.0, std::numeric_limits<double>::infinity()).empty());
}

TEST(SvgPlot, LineMapsDataToThePlotRectangle) {
  SvgPlot plot({.title = "t <1>", .x_label = "x [m]", .y_label = "y [m]", .width_px = 400, .height_px = 300,
                .x_min = 0.0, .x_max = 10.0, .y_min = 0.0, .y_max = 10.0});
  const std::vector<double> x{0.0, 10.0}, y{0.0, 10.0};
  plot.line("diag", x, y, "#ff0000");
  const std::string svg = plot.render();
  EXPECT_EQ(svg.rfind("<svg", 0), 0U);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find("t &lt;1&gt;"), std::string::npos);  // the title is escaped
  // Plot rectangle: left 66, right 16, top 30 (title) + 20 (legend), bottom 46.
  EXPECT_NE(svg.find(R"(points="66.0,254.0 384.0,50.0 ")"), std::string::npos) << svg;
  EXPECT_EQ(svg.find("no data"), std::string::npos);
}

TEST(SvgPlot, NonFiniteValuesBreakTheLine) {
  SvgPlot plot({});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> x{0, 1, 2, 3, 4}, y{0, 1, nan, 3, 4};
  plot.line("", x, y, "#000");
  EXPECT_EQ(count(plot.render(), "<polyline"), 2U);
}

TEST(SvgPlot, LongLinesAreThinnedButKeepTheirEnds) {
  SvgPlot plot({.x_min = 0.0, .x_max = 99999.0, .y_min = 0.0, .y_max = 1.0});
  std::vector<double> x(100000), y(100000, 0.5);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = static_cast<double>(i);
  plot.line("", x, y, "#000");
  const std::string svg = plot.render();
  const auto points = count(svg, ",");
  EXPECT_LE(points, 4100U);
  EXPECT_GE(points, 3900U);
  EXPECT_NE(svg.find("704.0,"), std::string::npos);  // last point at the right edge (720 - 16)
}

TEST(SvgPlot, EqualAspectKeepsMetresSquare) {
  SvgPlot plot({.width_px = 600, .height_px = 300, .equal_aspect = true});
  const std::vector<double> x{0.0, 10.0}, y{0.0, 10.0};
  plot.scatter("pts", x, y, "#000", 1.0, std::vector<double>{2.0, 2.0});
  const std::string svg = plot.render();
  // Both markers: radius = half the 2 m diameter in pixels; the same scale on x and y means the
  // vertical distance of the two centres equals the horizontal one.
  std::regex circle(R"re(<circle cx="([0-9.]+)" cy="([0-9.]+)" r="([0-9.]+)"/>)re");
  std::vector<std::array<double, 3>> c;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), circle); it != std::sregex_iterator(); ++it)
    c.push_back({std::stod((*it)[1]), std::stod((*it)[2]), std::stod((*it)[3])});
  ASSERT_EQ(c.size(), 2U) << svg;
  EXPECT_NEAR(c[1][0] - c[0][0], c[0][1] - c[1][1], 0.2);
  const double px_per_m = (c[1][0] - c[0][0]) / 10.0;
  EXPECT_NEAR(c[0][2], px_per_m, 0.1);
}

TEST(SvgPlot, EmptyPlotSaysSo) {
  SvgPlot plot({.title = "nothing"});
  EXPECT_TRUE(plot.empty());
  EXPECT_NE(plot.render().find("no data"), std::string::npos);
}

TEST(SvgPlot, ClipIdsAreUniqueWithinAPage) {
  SvgPlot a({}), b({});
  const std::string sa = a.render(), sb = b.render();
  std::smatch ma, mb;
  ASSERT_TRUE(std::regex_search(sa, ma, std::regex(R"re(clipPath id="([a-z0-9]+)")re")));
  ASSERT_TRUE(std::regex_search(sb, mb, std::regex(R"re(clipPath id="([a-z0-9]+)")re")));
  EXPECT_NE(ma[1].str(), mb[1].str());
}

}  // namespace
}  // namespace vtb::experiment
