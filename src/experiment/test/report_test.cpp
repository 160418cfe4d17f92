#include "vtb/experiment/report.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

namespace vtb::experiment {
namespace {

// A rover driving a straight line at 1 m/s along +x; the estimate is offset by 0.3 m in y and
// converges at t = 2 s.
RunTrace straight_line_trace() {
  RunTrace trace;
  trace.truth_topic = "rover.truth";
  for (int i = 0; i <= 100; ++i) trace.truth.push_back({0.1 * i, 0.1 * i, 0.0, 0.0});
  TraceSeries<TraceFix> est{"vgps.fix", "localization.visual_gps", {}};
  for (int i = 0; i <= 20; ++i) {
    const double t = 0.5 * i;
    est.samples.push_back({t, t, 0.3, true, 0.1, 0.09, 0.0, 0.09, t >= 2.0 ? 3 : 0});
  }
  trace.fixes.push_back(est);
  trace.fixes.push_back({"gps.fix", "sim.gps", {{1.0, 1.0, 0.5, false, 0.0, 1.0, 0.0, 1.0, 1}}});
  TraceSeries<TracePose> odom{"odometry.odom", "sim.odometry", {}};
  for (int i = 0; i <= 10; ++i) odom.samples.push_back({1.0 * i, 1.0 * i, 0.0, 0.0});
  trace.odometry.push_back(odom);
  trace.detections.push_back({"trees.landmarks", "perception.laser_tree_detector", {{5.0, 2.0, 1.0, 0.3, "tree"}}});
  trace.statistics.push_back({"vgps.statistics", {{"ess", {{1.0, 500.0}, {2.0, 800.0}}}}});
  return trace;
}

TEST(ErrorRows, ErrorsAndNeesByHand) {
  const RunTrace trace = straight_line_trace();
  const auto rows = error_rows(trace);
  ASSERT_EQ(rows.size(), 21U);  // every estimate sample lies within the truth's time range
  for (const auto& r : rows) {
    EXPECT_NEAR(r.error_m, 0.3, 1e-12);
    EXPECT_NEAR(r.heading_error_rad, 0.1, 1e-12);
    EXPECT_NEAR(r.nees, 0.09 / 0.09, 1e-12);  // (0.3^2) / 0.09 = 1
  }
  EXPECT_EQ(estimate_series(trace)->topic, "vgps.fix");  // the localization output, not the GPS
}

TEST(MetricsCsv, HeaderAndOneRowPerEstimate) {
  const auto dir = std::filesystem::temp_directory_path() / "vtb_report_test";
  std::filesystem::create_directories(dir);
  write_metrics_csv(dir / "metrics.csv", straight_line_trace());
  std::ifstream in(dir / "metrics.csv");
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("t_s,truth_x_m,", 0), 0U);
  std::size_t n = 0;
  std::string first;
  while (std::getline(in, line)) {
    if (n == 0) first = line;
    ++n;
  }
  EXPECT_EQ(n, 21U);
  EXPECT_EQ(first.rfind("0,0,0,0,0,0.3,0.1,0,0.3", 0), 0U) << first;
}

TEST(Report, SelfContainedWithPlotsAndMetrics) {
  const RunTrace trace = straight_line_trace();
  ReportInputs in;
  in.summary = {{"scenario", "scenarios/test.yaml"},
                {"description", "a <test>"},
                {"seed", 7},
                {"metrics", {{"ate_rmse_m", 0.3}, {"convergence_time_s", 2.0}, {"missing", nullptr}}},
                {"components", {{"vgps", {{"type", "localization.visual_gps"}, {"ticks", 0}, {"reactions", 21}}}}}};
  in.trace = &trace;
  in.map = {{3.0, 1.0, 0.4, "tree"}, {6.0, -1.0, 1.0, "rock"}};
  in.map_source = "global map";
  const std::string html = render_report(in);
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0U);
  EXPECT_EQ(html.find("<script"), std::string::npos);  // nothing to run, nothing to fetch
  EXPECT_EQ(html.find("http://"), html.find("http://www.w3.org/2000/svg"));
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_NE(html.find("a &lt;test&gt;"), std::string::npos);
  EXPECT_NE(html.find("ate_rmse_m"), std::string::npos);
  EXPECT_NE(html.find(">0.3<"), std::string::npos);
  std::size_t svgs = 0;
  for (auto p = html.find("<svg"); p != std::string::npos; p = html.find("<svg", p + 1)) ++svgs;
  EXPECT_GE(svgs, 4U);  // trajectory, position error, heading error, ESS
  EXPECT_NE(html.find("vgps.statistics — effective sample size"), std::string::npos);
  for (const char* legend : {"ground truth", "Visual GPS vgps.fix", "GPS gps.fix", "dead reckoning odometry.odom",
                             "tree (global map, 1)", "rock (global map, 1)", "detections trees.landmarks",
                             "not converged"})
    EXPECT_NE(html.find(legend), std::string::npos) << legend;
  EXPECT_EQ(html.find("no data"), std::string::npos);
}

TEST(Report, RunWithoutEstimateStillRenders) {
  RunTrace trace;
  ReportInputs in;
  in.summary = {{"scenario", "x.yaml"}};
  in.trace = &trace;
  const std::string html = render_report(in);
  EXPECT_NE(html.find("No metrics"), std::string::npos);
  EXPECT_NE(html.find("no data"), std::string::npos);  // the empty trajectory plot says so
  EXPECT_EQ(html.find("Component network"), std::string::npos) << "no board, no drawing";
}

TEST(Report, DrawsTheComponentNetwork) {
  RunTrace trace;
  ReportInputs in;
  in.summary = {{"scenario", "x.yaml"}};
  in.trace = &trace;
  BoardGraph g;
  g.title = "x.yaml";
  g.nodes.push_back({"gps", "sim.gps", ComponentKind::kSimulatedSensor, true, false, {}, {{"fix", "vtb.GpsFix", "", 1}}});
  g.nodes.push_back({"gps_error", "error.gps", ComponentKind::kErrorModel, false, true,
                     {{"in", "vtb.GpsFix", InputKind::kTrigger, "", true}}, {{"out", "vtb.GpsFix", "", 0}}});
  g.edges.push_back({"gps", "fix", "gps_error", "in", "vtb.GpsFix", InputKind::kTrigger});
  in.network = g;
  const std::string html = render_report(in);
  const auto section = html.find("<h2>Component network</h2>");
  ASSERT_NE(section, std::string::npos);
  EXPECT_LT(section, html.find("</body>"));
  const auto svg = html.find("<svg", section);
  ASSERT_NE(svg, std::string::npos);
  EXPECT_LT(svg, html.find("</svg>", svg));
  for (const char* text : {">gps</text>", ">gps_error</text>", ">vtb.GpsFix</text>", "disabled: passes its input through"})
    EXPECT_NE(html.find(text, section), std::string::npos) << text;
  // The legend names the kinds drawn, with their colours, and the disabled grey.
  const auto legend = html.find("<p class=\"note\">", section);
  for (const auto kind : {std::optional(ComponentKind::kSimulatedSensor), std::optional(ComponentKind::kErrorModel)}) {
    const std::string swatch = "background:" + std::string(kind_fill_colour(kind)) + "\"></span>" + kind_name(kind);
    EXPECT_NE(html.find(swatch, legend), std::string::npos) << swatch;
  }
  EXPECT_NE(html.find("background:" + std::string(disabled_fill_colour()) + "\"></span>disabled", legend), std::string::npos);
  EXPECT_EQ(html.find("<?xml"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
}

}  // namespace
}  // namespace vtb::experiment
