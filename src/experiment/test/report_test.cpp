#include "vtb/experiment/report.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "vtb/core/error.hpp"
#include "vtb/experiment/run_trace.hpp"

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

// The filter's state as a timeline under the error plot: one band per interval in the state's
// colour (searching 0-2 s grey, ambiguous 2-3 s orange, converged 3-10 s green); none without a
// "state" series.
TEST(Report, DrawsTheStateTimelineUnderTheErrorPlot) {
  RunTrace trace = straight_line_trace();
  trace.statistics[0].fields["state"] = {{0.0, 0.0}, {1.0, 0.0}, {2.0, 1.0}, {3.0, 2.0}, {10.0, 2.0}};
  ReportInputs in;
  in.summary = {{"scenario", "scenarios/test.yaml"}, {"metrics", nlohmann::json::object()}};
  in.trace = &trace;
  const std::string html = render_report(in);
  const auto title = html.find("vgps.statistics — state: searching (grey), ambiguous (orange), converged (green)");
  ASSERT_NE(title, std::string::npos);
  EXPECT_GT(title, html.find("Error against time"));
  EXPECT_LT(title, html.find("Filter statistics"));
  const std::string svg = html.substr(title, html.find("</svg>", title) - title);
  for (const char* colour : {"#999999", "#ff9900", "#2ca02c"}) EXPECT_NE(svg.find(colour), std::string::npos) << colour;
  for (const char* name : {">searching<", ">ambiguous<", ">converged<"}) EXPECT_NE(svg.find(name), std::string::npos) << name;
  trace.statistics[0].fields.erase("state");
  EXPECT_EQ(render_report(in).find("— state:"), std::string::npos);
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

namespace vtb::experiment {
namespace {

std::filesystem::path trace_file(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "vtb_read_trace";
  std::filesystem::create_directories(dir);
  const auto p = dir / name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

TEST(ReadTrace, ReadsEverySeriesAndThinsLongOnesEvenly) {
  std::string text = "vtb-trace\t1\t0.5\ntruth\trover.truth\nseries\tfix\t0\tvgps.fix\tlocalization.visual_gps\n"
                     "series\todometry\t0\todo.odom\tsim.odometry\nseries\tdetections\t0\ttrees.landmarks\tperception.x\n"
                     "series\tstatistics\t0\tvgps.statistics\tlocalization.visual_gps\n";
  for (int i = 0; i < 25; ++i) {
    text += fmt::format("T\t{}\t{}\t0\t0\n", 0.1 * i, 0.1 * i);
    text += fmt::format("S\t0\t{}\tess\t{}\n", 0.1 * i, 100 + i);
    text += fmt::format("S\t0\t{}\tspread\t{}\n", 0.1 * i, 0.5);
  }
  text += "F\t0\t1\t1.5\t0.25\t1\t0.1\t0.09\t0\t0.09\t3\nO\t0\t1\t1\t0\tnan\nD\t0\t1\t2\t1\t0.3\ttree\nD\t0\t1\t3\t1\t0.3\trock\n"
          "P\trocks\t1\tsnapshot-rocks-0.jpg\n";
  RunTrace full = read_trace(trace_file("full.tsv", text));
  EXPECT_DOUBLE_EQ(full.start_s, 0.5);
  EXPECT_EQ(full.truth_topic, "rover.truth");
  ASSERT_EQ(full.truth.size(), 25U);
  EXPECT_DOUBLE_EQ(full.truth[24].x_m, 0.1 * 24);  // the shortest text reads back to the same double
  ASSERT_EQ(full.fixes.size(), 1U);
  EXPECT_EQ(full.fixes[0].component_type, "localization.visual_gps");
  ASSERT_EQ(full.fixes[0].samples.size(), 1U);
  EXPECT_TRUE(full.fixes[0].samples[0].has_heading);
  EXPECT_EQ(full.fixes[0].samples[0].status, 3);
  EXPECT_TRUE(std::isnan(full.odometry[0].samples[0].heading));
  EXPECT_EQ(full.detections[0].samples[1].landmark_class, "rock");
  EXPECT_EQ(full.statistics[0].fields.at("ess").size(), 25U);
  ASSERT_EQ(full.snapshots.size(), 1U);
  EXPECT_EQ(full.snapshots[0].component, "rocks");
  EXPECT_EQ(full.snapshots[0].file, "snapshot-rocks-0.jpg");

  // 25 samples into at most 10: every third one (ceil(25 / 10)), the first included; each
  // statistics field on its own; detections cut after the first max_detections.
  const RunTrace thin = read_trace(trace_file("full.tsv", text), TraceReadOptions{10, 1});
  ASSERT_EQ(thin.truth.size(), 9U);
  EXPECT_DOUBLE_EQ(thin.truth[1].t_s, 0.1 * 3);
  EXPECT_EQ(thin.statistics[0].fields.at("ess").size(), 9U);
  EXPECT_EQ(thin.statistics[0].fields.at("spread").size(), 9U);
  EXPECT_DOUBLE_EQ(thin.statistics[0].fields.at("ess")[2].second, 106.0);
  EXPECT_EQ(thin.detections[0].samples.size(), 1U);
}

TEST(ReadTrace, NamesTheLineOfADamagedTrace) {
  const auto expect_error = [](const std::string& text, const std::string& needle) {
    try {
      (void)read_trace(trace_file("bad.tsv", text));
      ADD_FAILURE() << "read: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error("ODOM 1 2 3\n", "bad.tsv:1: error: not a vtb run trace");
  expect_error("vtb-trace\t1\t0\nT\t1\t2\tx\t4\n", "bad.tsv:2: error: not a number: 'x'");
  expect_error("vtb-trace\t1\t0\nF\t3\t1\t1\t1\t1\t1\t1\t1\t1\t1\n", "bad.tsv:2: error: series '3' is not declared");
  expect_error("vtb-trace\t1\t0\nT\t1\t2\n", "bad.tsv:2: error: a 'T' line has 3 fields, not 5");
  expect_error("vtb-trace\t1\t0\nP\trocks\t1\t../../etc/passwd\n", "bad.tsv:2: error: a snapshot must be");
  EXPECT_THROW((void)read_trace("/dev/zero"), InputError);
}

}  // namespace
}  // namespace vtb::experiment
