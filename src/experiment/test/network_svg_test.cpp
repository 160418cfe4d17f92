// network_svg(): Graphviz lays the network out in-process; the SVG is well-formed XML with one
// root <svg>, holds every component's name as text, references nothing outside itself, and is
// the same for the same graph.

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <optional>
#include <string>
#include <vector>

#include "vtb/core/error.hpp"
#include "vtb/experiment/network_svg.hpp"

namespace vtb::experiment {
namespace {

/// A small well-formedness check of XML: matched tags, quoted attributes, known entities.
/// Returns what is wrong, or nullopt; `texts` receives the character data of <text> elements.
std::optional<std::string> xml_problem(const std::string& xml, std::vector<std::string>& texts) {
  std::vector<std::string> open;
  std::size_t roots = 0;
  std::size_t i = 0;
  const auto entity_ok = [](const std::string& s, std::size_t at) {
    const std::size_t end = s.find(';', at);
    if (end == std::string::npos || end - at > 10) return false;
    const std::string name = s.substr(at + 1, end - at - 1);
    return name == "amp" || name == "lt" || name == "gt" || name == "quot" || name == "apos" ||
           (name.size() > 1 && name[0] == '#');
  };
  while (i < xml.size()) {
    if (xml[i] != '<') {
      const std::size_t end = std::min(xml.find('<', i), xml.size());
      for (std::size_t k = i; k < end; ++k)
        if (xml[k] == '&' && !entity_ok(xml, k)) return "bad entity at " + std::to_string(k);
      if (!open.empty() && open.back() == "text") texts.push_back(xml.substr(i, end - i));
      i = end;
      continue;
    }
    if (xml.compare(i, 4, "<!--") == 0) {
      const std::size_t end = xml.find("-->", i);
      if (end == std::string::npos) return "unclosed comment";
      i = end + 3;
      continue;
    }
    if (xml.compare(i, 2, "<?") == 0 || xml.compare(i, 2, "<!") == 0) return "prolog or DOCTYPE inside the SVG";
    const std::size_t end = xml.find('>', i);
    if (end == std::string::npos) return "unclosed tag at " + std::to_string(i);
    std::string tag = xml.substr(i + 1, end - i - 1);
    i = end + 1;
    if (tag.starts_with('/')) {
      if (open.empty() || open.back() != tag.substr(1)) return "unmatched </" + tag.substr(1) + ">";
      open.pop_back();
      continue;
    }
    const bool self_closing = tag.ends_with('/');
    if (self_closing) tag.pop_back();
    const std::string name = tag.substr(0, tag.find_first_of(" \n\t"));
    // Attributes: name="value" pairs, values without '<' and with valid entities.
    for (std::size_t k = name.size(); k < tag.size();) {
      while (k < tag.size() && std::isspace(static_cast<unsigned char>(tag[k]))) ++k;
      if (k >= tag.size()) break;
      const std::size_t eq = tag.find('=', k);
      if (eq == std::string::npos || eq + 1 >= tag.size() || (tag[eq + 1] != '"' && tag[eq + 1] != '\''))
        return "unquoted attribute in <" + name + ">";
      const std::size_t close = tag.find(tag[eq + 1], eq + 2);
      if (close == std::string::npos) return "unclosed attribute in <" + name + ">";
      for (std::size_t v = eq + 2; v < close; ++v) {
        if (tag[v] == '<') return "'<' in an attribute of <" + name + ">";
        if (tag[v] == '&' && !entity_ok(tag, v)) return "bad entity in an attribute of <" + name + ">";
      }
      k = close + 1;
    }
    if (open.empty()) ++roots;
    if (!self_closing) open.push_back(name);
  }
  if (!open.empty()) return "unclosed <" + open.back() + ">";
  if (roots != 1) return std::to_string(roots) + " root elements";
  return std::nullopt;
}

TEST(NetworkSvg, TheXmlCheckFindsBrokenXml) {
  std::vector<std::string> texts;
  EXPECT_FALSE(xml_problem("<svg a=\"1\"><g><text>x &amp; y</text></g><path d='M0'/></svg>", texts));
  EXPECT_EQ(texts, std::vector<std::string>{"x &amp; y"});
  for (const char* broken : {"<svg><g></svg>", "<svg>", "<svg a=1></svg>", "<svg>a & b</svg>", "<svg/><svg/>",
                             "<?xml version=\"1.0\"?><svg/>", "<svg a=\"<\"/>", "<svg a=\"&nbsp;\"/>"})
    EXPECT_TRUE(xml_problem(broken, texts)) << broken;
}

BoardGraph sample_graph() {
  BoardGraph g;
  g.title = "sample.yaml — a <small> & \"odd\" network";
  g.nodes.push_back({"laser", "sim.laser_2d", ComponentKind::kSimulatedSensor, true, false,
                     {{"truth", "vtb.Pose3DWithCovariance", InputKind::kPassive, "the pose", true}},
                     {{"scan", "vtb.LaserScan", "ideal scan", 1}}});
  g.nodes.push_back({"noise", "error.range_noise", ComponentKind::kErrorModel, false, true,
                     {{"in", "vtb.LaserScan", InputKind::kTrigger, "ideal", true}},
                     {{"out", "vtb.LaserScan", "realistic", 1}}});
  g.nodes.push_back({"trees", "perception.laser_tree_detector", ComponentKind::kPerception, true, false,
                     {{"scan", "vtb.LaserScan", InputKind::kTrigger, "scan", true}},
                     {{"landmarks", "vtb.LandmarkObservations", "trees seen", 0}}});
  g.nodes.push_back({"rover", "sim.rover", ComponentKind::kSimulation, true, false, {},
                     {{"truth", "vtb.Pose3DWithCovariance", "true pose", 1}}});
  g.edges.push_back({"rover", "truth", "laser", "truth", "vtb.Pose3DWithCovariance", InputKind::kPassive});
  g.edges.push_back({"laser", "scan", "noise", "in", "vtb.LaserScan", InputKind::kTrigger});
  g.edges.push_back({"noise", "out", "trees", "scan", "vtb.LaserScan", InputKind::kTrigger});
  return g;
}

TEST(NetworkSvg, IsWellFormedXmlWithEveryComponentName) {
  const std::string svg = network_svg(sample_graph());
  ASSERT_EQ(svg.rfind("<svg", 0), 0U) << svg.substr(0, 200);
  std::vector<std::string> texts;
  const auto problem = xml_problem(svg, texts);
  ASSERT_FALSE(problem) << *problem << "\n" << svg;
  for (const std::string name : {"laser", "noise", "trees", "rover"})
    EXPECT_NE(std::find(texts.begin(), texts.end(), name), texts.end()) << name << " is not a <text> of the SVG";
  // Ports and edge labels are text too; the disabled model says so.
  for (const std::string text : {"scan", "landmarks", "vtb.LaserScan", "vtb.Pose3DWithCovariance"})
    EXPECT_NE(std::find(texts.begin(), texts.end(), text), texts.end()) << text;
  EXPECT_NE(svg.find("disabled: passes its input through"), std::string::npos);
  EXPECT_NE(svg.find("a &lt;small&gt; &amp; &quot;odd&quot; network"), std::string::npos) << "the title, escaped";
  // The passive edge is dashed.
  EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);
}

TEST(NetworkSvg, IsSelfContainedAndDeterministic) {
  const std::string svg = network_svg(sample_graph());
  EXPECT_EQ(svg.find("<script"), std::string::npos);
  EXPECT_EQ(svg.find("<image"), std::string::npos);
  EXPECT_EQ(svg.find("DOCTYPE"), std::string::npos);
  EXPECT_EQ(svg.find("href=\"http"), std::string::npos);
  EXPECT_EQ(svg, network_svg(sample_graph()));
}

TEST(NetworkSvg, AnEmptyNetworkIsStillAPicture) {
  BoardGraph g;
  g.title = "empty";
  std::vector<std::string> texts;
  const std::string svg = network_svg(g);
  EXPECT_FALSE(xml_problem(svg, texts)) << svg;
}

TEST(NetworkSvg, BadDotIsARuntimeErrorWithGraphvizMessage) {
  try {
    (void)dot_to_svg("digraph { a -> ");
    FAIL() << "no error";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("could not read the graph"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("syntax error"), std::string::npos) << e.what();
  }
  // Graphviz is usable again afterwards.
  EXPECT_EQ(network_svg(sample_graph()).rfind("<svg", 0), 0U);
}

}  // namespace
}  // namespace vtb::experiment
