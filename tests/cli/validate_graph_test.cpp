// `vtb validate SCENARIO --graph FILE.svg|FILE.dot` end to end: every shipped scenario draws (or,
// for the MRCLAM replay scenarios, says why it cannot), the drawing follows --set and --ideal,
// other file names are bad usage, a failed validation leaves no file, and docs/networks.md with
// its drawings is what scripts/draw-networks makes now.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "../support/run_vtb.hpp"

namespace {

namespace fs = std::filesystem;

using vtb::test::Result;
using vtb::test::scratch;
using vtb::test::vtb;

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<fs::path> shipped_scenarios() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(fs::path(VTB_SOURCE_DIR) / "scenarios"))
    if (e.path().extension() == ".yaml") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

/// The component names of the DOT text's nodes.
std::vector<std::string> dot_nodes(const std::string& dot) {
  std::vector<std::string> names;
  const std::regex node("^  \"([^\"]+)\" \\[label=<", std::regex::multiline);
  for (auto it = std::sregex_iterator(dot.begin(), dot.end(), node); it != std::sregex_iterator(); ++it)
    names.push_back((*it)[1]);
  return names;
}

/// The DOT statement of node `name`.
std::string node_line(const std::string& dot, const std::string& name) {
  const auto at = dot.find("\n  \"" + name + "\" [label=<");
  return at == std::string::npos ? std::string() : dot.substr(at + 1, dot.find('\n', at + 1) - at - 1);
}

/// "N components, M connections" of validate's message.
std::pair<int, int> counts(const std::string& output) {
  std::smatch m;
  if (!std::regex_search(output, m, std::regex("\\((\\d+) components, (\\d+) connections"))) return {-1, -1};
  return {std::stoi(m[1]), std::stoi(m[2])};
}

TEST(ValidateGraph, DrawsEveryShippedScenario) {
  const fs::path dir = scratch("validate-graph", true);
  std::size_t drawn = 0;
  for (const auto& scenario : shipped_scenarios()) {
    const std::string name = scenario.stem().string();
    const fs::path dot_file = dir / (name + ".dot");
    const fs::path svg_file = dir / (name + ".svg");
    const Result dot = vtb("validate " + scenario.string() + " --graph " + dot_file.string());
    const Result svg = vtb("validate " + scenario.string() + " --graph " + svg_file.string());
    if (name.rfind("mrclam", 0) == 0) {
      // Their map is an attachment of the recording they replay: no board without one.
      EXPECT_EQ(dot.status, 2) << dot.output;
      EXPECT_NE(dot.output.find("needs a recording"), std::string::npos) << dot.output;
      EXPECT_FALSE(fs::exists(dot_file) || fs::exists(svg_file) || fs::exists(dot_file.string() + ".tmp")) << name;
      continue;
    }
    ASSERT_EQ(dot.status, 0) << dot.output;
    ASSERT_EQ(svg.status, 0) << svg.output;
    ++drawn;
    EXPECT_NE(dot.output.find("network drawn in " + dot_file.string()), std::string::npos) << dot.output;
    EXPECT_FALSE(fs::exists(svg_file.string() + ".tmp"));
    const std::string dot_text = read_file(dot_file);
    const std::string svg_text = read_file(svg_file);
    ASSERT_EQ(dot_text.rfind("digraph", 0), 0U) << name;
    ASSERT_EQ(svg_text.rfind("<svg", 0), 0U) << name;
    EXPECT_NE(svg_text.find("</svg>"), std::string::npos) << name;
    // One node per component of the built board (the rover and others added by sections included).
    const auto [components, connections] = counts(dot.output);
    const auto nodes = dot_nodes(dot_text);
    EXPECT_EQ(static_cast<int>(nodes.size()), components) << name << "\n" << dot.output;
    const std::regex edge(":o[0-9]+:e -> \"[^\"]+\":i[0-9]+:w \\[label=\"vtb\\.[A-Za-z0-9]+\"");
    EXPECT_EQ(static_cast<int>(std::distance(std::sregex_iterator(dot_text.begin(), dot_text.end(), edge),
                                             std::sregex_iterator())),
              connections)
        << name << ": one typed edge per connection";
    for (const auto& n : nodes) EXPECT_NE(svg_text.find(">" + n + "</text>"), std::string::npos) << name << ": " << n;
  }
  EXPECT_GE(drawn, 4U);
}

TEST(ValidateGraph, FollowsSetAndIdeal) {
  const fs::path dir = scratch("validate-graph-set", true);
  const std::string forest = std::string(VTB_SOURCE_DIR) + "/scenarios/forest.yaml";
  const fs::path plain = dir / "plain.dot", ideal = dir / "ideal.dot", off = dir / "off.dot";
  ASSERT_EQ(vtb("validate " + forest + " --graph " + plain.string()).status, 0);
  ASSERT_EQ(vtb("validate " + forest + " --ideal --graph " + ideal.string()).status, 0);
  ASSERT_EQ(vtb("validate " + forest + " --set trees_front.enabled=false --graph " + off.string()).status, 0);
  const std::string p = read_file(plain), i = read_file(ideal), o = read_file(off);
  std::size_t error_models = 0;
  for (const auto& n : dot_nodes(i)) {
    const bool is_error_model = node_line(i, n).find("· error model") != std::string::npos;
    error_models += is_error_model ? 1 : 0;
    EXPECT_EQ(node_line(i, n).find("disabled: passes its input through") != std::string::npos, is_error_model) << n;
    EXPECT_EQ(node_line(p, n).find("disabled"), std::string::npos) << n;
  }
  EXPECT_GE(error_models, 4U);
  EXPECT_NE(node_line(o, "trees_front").find("<BR/>disabled</FONT>"), std::string::npos) << node_line(o, "trees_front");
  EXPECT_EQ(node_line(o, "trees_rear").find("disabled"), std::string::npos);
}

TEST(ValidateGraph, OtherFileNamesAreBadUsage) {
  const fs::path dir = scratch("validate-graph-bad", true);
  const std::string demo = std::string(VTB_SOURCE_DIR) + "/scenarios/board-demo.yaml";
  for (const std::string file : {"net.png", "net", "net.svg.txt"}) {
    const Result r = vtb("validate " + demo + " --graph " + (dir / file).string());
    EXPECT_EQ(r.status, 2) << file << ": " << r.output;
    EXPECT_NE(r.output.find(".svg"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(".dot"), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one clear message:\n" << r.output;
  }
  EXPECT_TRUE(fs::is_empty(dir)) << "no file written";
}

TEST(ValidateGraph, AFailedValidationLeavesTheFileAlone) {
  const fs::path dir = scratch("validate-graph-fail", true);
  const fs::path file = dir / "net.svg";
  std::ofstream(file) << "before";
  const Result r = vtb("validate " + std::string(VTB_SOURCE_DIR) + "/tests/fixtures/bad/cycle.yaml --graph " + file.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(read_file(file), "before");
  EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
}

TEST(ValidateGraph, DocsNetworksAreUpToDate) {
  const fs::path dir = scratch("draw-networks", true);
  const Result r = vtb::test::run_shell(std::string(VTB_SOURCE_DIR) + "/scripts/draw-networks --vtb " VTB_EXECUTABLE
                                        " --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path docs = fs::path(VTB_SOURCE_DIR) / "docs";
  const char* stale = "is stale: run `make docs` (scripts/draw-networks) and commit it";
  EXPECT_EQ(read_file(dir / "networks.md"), read_file(docs / "networks.md")) << "docs/networks.md " << stale;
  std::set<std::string> made, committed;
  for (const auto& e : fs::directory_iterator(dir / "images")) made.insert(e.path().filename().string());
  for (const auto& e : fs::directory_iterator(docs / "images"))
    if (e.path().filename().string().rfind("network-", 0) == 0) committed.insert(e.path().filename().string());
  EXPECT_EQ(made, committed) << "docs/images/network-*.svg " << stale;
  for (const auto& f : made)
    EXPECT_EQ(read_file(dir / "images" / f), read_file(docs / "images" / f)) << "docs/images/" << f << " " << stale;
  EXPECT_GE(made.size(), 4U);
}

}  // namespace
