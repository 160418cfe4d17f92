// vtb run writes report.html and metrics.csv; the report opens in headless Chromium with rendered,
// non-empty SVG plots and no console errors.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../support/headless_browser.hpp"
#include "../support/run_vtb.hpp"

namespace {

using vtb::test::count_of;

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(RunReport, ForestRunWritesReportAndMetricsCsv) {
  const auto dir = vtb::test::scratch("run_report_forest");
  const auto r = vtb::test::vtb("run " VTB_SOURCE_DIR "/scenarios/forest.yaml --duration 20 --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string html = read_file(dir / "report.html");
  ASSERT_FALSE(html.empty());
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_NE(html.find("ground truth"), std::string::npos);
  EXPECT_NE(html.find("data:image/png;base64,"), std::string::npos);  // the terrain picture is inline
  EXPECT_GE(count_of(html, "<svg"), 2U);
  // The board as it ran: every component of the summary is a node of the network drawing.
  const auto network = html.find("<h2>Component network</h2>");
  ASSERT_NE(network, std::string::npos);
  const auto summary = nlohmann::json::parse(read_file(dir / "summary.json"));
  for (const auto& [name, component] : summary["components"].items()) {
    if (name == "board") continue;  // the board's own event component: drawn only when connected
    EXPECT_NE(html.find(">" + name + "</text>", network), std::string::npos) << name;
  }
  // metrics.csv: a header and rows (the forest scenario's GPS is the estimate series until a
  // localization component runs).
  std::ifstream csv(dir / "metrics.csv");
  std::string header, row;
  ASSERT_TRUE(std::getline(csv, header));
  EXPECT_EQ(header.rfind("t_s,truth_x_m,truth_y_m", 0), 0U);
  std::size_t rows = 0;
  while (std::getline(csv, row)) ++rows;
  EXPECT_GT(rows, 50U);
}

TEST(RunReport, RendersInHeadlessChromiumWithoutConsoleErrors) {
  const auto chromium = vtb::test::chromium_binary();
  if (!chromium) GTEST_SKIP() << "chromium is not installed (scripts/install-deps installs it)";
  const auto dir = vtb::test::scratch("run_report_browser", true);
  const auto r = vtb::test::vtb("run " VTB_SOURCE_DIR "/scenarios/forest.yaml --duration 20 --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto page = vtb::test::render_page(*chromium, dir / "report.html", dir, dir / "report.png");
  ASSERT_EQ(page.status, 0) << page.log;
  // The rendered DOM holds the SVG plots with drawn series (polylines / markers), not empty frames.
  EXPECT_GE(count_of(page.dom, "<svg"), 2U);
  EXPECT_GE(count_of(page.dom, "<polyline"), 2U);
  EXPECT_NE(page.dom.find("<image"), std::string::npos);
  // The component network is in the rendered page (Graphviz's SVG, inline).
  EXPECT_NE(page.dom.find("Component network"), std::string::npos);
  EXPECT_NE(page.dom.find("class=\"graph\""), std::string::npos);
  EXPECT_NE(page.dom.find(">visual_gps</text>"), std::string::npos);
  EXPECT_EQ(page.log.find("CONSOLE"), std::string::npos) << page.log;
  EXPECT_EQ(page.log.find("Uncaught"), std::string::npos) << page.log;
  EXPECT_EQ(page.log.find("ERR_FILE_NOT_FOUND"), std::string::npos) << page.log;
  ASSERT_TRUE(std::filesystem::exists(dir / "report.png"));
  EXPECT_GT(std::filesystem::file_size(dir / "report.png"), 20000U);  // a real picture, not a blank page
}

}  // namespace
