// board_graph() and to_dot(): every component, port and connection of a built board is in the
// drawing, with the payload type on each edge, passive inputs marked, disabled components greyed,
// and the fill colour taken from the registry's kind.

#include <gtest/gtest.h>

#include <algorithm>
#include <regex>

#include "test_components.hpp"
#include "vtb/board/graph.hpp"

namespace vtb {
namespace {

// walk -> pass (disabled in the file: bypass) -> gain (disabled by --set: no bypass) -> sum.a;
// offset -> sum.b (passive); sum -> detector. vec and reader have unconnected inputs.
const std::string kScenario =
    "seed: 1\nduration: 1\ndescription: graph test\ncomponents:\n"
    "  - name: walk\n    type: util.random_walk\n"
    "  - name: pass\n    type: util.pass\n    params: {enabled: false}\n"
    "  - name: gain\n    type: util.gain\n"
    "  - name: offset\n    type: util.constant\n"
    "  - name: sum\n    type: util.sum\n"
    "  - name: detector\n    type: test.detector\n"
    "  - name: vec\n    type: test.needs_param\n    params: {size_m: 1}\n"
    "  - name: reader\n    type: test.slow_reader\n"
    "connections:\n  - walk.out -> pass.in\n  - pass.out -> gain.in\n  - gain.out -> sum.a\n"
    "  - offset.out -> sum.b\n  - sum.out -> detector.in\n";

/// Takes the board's events.
class EventSink final : public Component {
 public:
  explicit EventSink(const ComponentContext& ctx) : Component(ctx) {}
  Input<Event>& in = input<Event>("in", InputKind::kTrigger, "board events");
};

const Registry& registry() {
  static const Registry r = [] {
    Registry reg = test::test_registry();
    // A type whose name says nothing about its kind: the colour must come from the registry.
    reg.add_component<test::Sink>("test.detector", ComponentKind::kPerception, "a sink registered as perception");
    reg.add_component<EventSink>("test.event_sink", ComponentKind::kUtility, "takes events");
    return reg;
  }();
  return r;
}

struct Built {
  std::unique_ptr<Board> board;
  BoardGraph graph;
  std::string dot;
};

Built build(std::vector<std::string> sets = {"gain.enabled=false"}) {
  Scenario s = parse_scenario(kScenario, "graph.yaml");
  for (const auto& set : sets) add_override(s, set);
  Built b;
  b.board = std::make_unique<Board>(s, registry());
  b.graph = board_graph(*b.board, registry());
  b.dot = to_dot(b.graph);
  return b;
}

/// The DOT statement of node `name` (one line).
std::string node_line(const std::string& dot, const std::string& name) {
  const auto at = dot.find("\n  \"" + name + "\" [label=<");
  if (at == std::string::npos) return {};
  return dot.substr(at + 1, dot.find('\n', at + 1) - at - 1);
}

/// The DOT statements of edges from producer to consumer.
std::vector<std::string> edge_lines(const std::string& dot, const std::string& producer, const std::string& consumer) {
  std::vector<std::string> lines;
  const std::regex edge("^  \"" + producer + "\":o[0-9]+:e -> \"" + consumer + "\":i[0-9]+:w .*$", std::regex::multiline);
  for (auto it = std::sregex_iterator(dot.begin(), dot.end(), edge); it != std::sregex_iterator(); ++it)
    lines.push_back(it->str());
  return lines;
}

const GraphNode& node(const BoardGraph& g, const std::string& name) {
  const auto it = std::find_if(g.nodes.begin(), g.nodes.end(), [&](const GraphNode& n) { return n.name == name; });
  EXPECT_NE(it, g.nodes.end()) << name;
  return *it;
}

TEST(BoardGraph, HasEveryComponentPortAndConnection) {
  const Built b = build();
  std::vector<std::string> names;
  for (const auto& n : b.graph.nodes) names.push_back(n.name);
  // Execution order; the board's own event component only when something is connected to it.
  EXPECT_EQ(names, (std::vector<std::string>{"walk", "pass", "gain", "offset", "sum", "detector", "vec", "reader"}));
  EXPECT_EQ(b.graph.title, "graph.yaml — graph test");
  ASSERT_EQ(b.graph.edges.size(), 5U);
  for (const auto* c : b.board->order()) {
    if (c->name() == "board") continue;
    const std::string line = node_line(b.dot, c->name());
    ASSERT_FALSE(line.empty()) << c->name() << " is not a node of\n" << b.dot;
    EXPECT_NE(line.find(c->type()), std::string::npos) << line;
    for (std::size_t i = 0; i < c->inputs().size(); ++i) {
      const std::string cell = "PORT=\"i" + std::to_string(i) + "\"";
      ASSERT_NE(line.find(cell), std::string::npos) << c->name() << "." << c->inputs()[i]->name() << ": " << line;
      EXPECT_NE(line.find(c->inputs()[i]->name(), line.find(cell)), std::string::npos) << line;
    }
    for (std::size_t i = 0; i < c->outputs().size(); ++i) {
      const std::string cell = "PORT=\"o" + std::to_string(i) + "\"";
      ASSERT_NE(line.find(cell), std::string::npos) << c->name() << "." << c->outputs()[i]->name() << ": " << line;
      EXPECT_NE(line.find(c->outputs()[i]->name(), line.find(cell)), std::string::npos) << line;
    }
  }
  for (const auto& c : b.board->scenario().connections) {
    const auto lines = edge_lines(b.dot, c.producer, c.consumer);
    ASSERT_EQ(lines.size(), 1U) << c.to_string() << "\n" << b.dot;
    EXPECT_NE(lines[0].find("label=\"vtb.Scalar\""), std::string::npos) << lines[0];
    EXPECT_NE(lines[0].find(c.producer + "." + c.output + " -> " + c.consumer + "." + c.input), std::string::npos)
        << lines[0];
  }
  // sum has two inputs: a is port i0, b is port i1, and the edges end on them.
  EXPECT_NE(edge_lines(b.dot, "gain", "sum")[0].find("\"sum\":i0:w"), std::string::npos);
  EXPECT_NE(edge_lines(b.dot, "offset", "sum")[0].find("\"sum\":i1:w"), std::string::npos);
}

TEST(BoardGraph, UnconnectedPortsAreDrawnGrey) {
  const Built b = build();
  const GraphNode& vec = node(b.graph, "vec");
  ASSERT_EQ(vec.inputs.size(), 1U);
  EXPECT_FALSE(vec.inputs[0].connected);
  EXPECT_EQ(vec.inputs[0].type, "vtb.Vector3");
  EXPECT_NE(node_line(b.dot, "vec").find("<FONT COLOR=\"#8a8a8a\">vec</FONT>"), std::string::npos)
      << node_line(b.dot, "vec");
  EXPECT_EQ(node(b.graph, "detector").outputs.size(), 0U);
  EXPECT_NE(node_line(b.dot, "reader").find("<I>in</I>"), std::string::npos) << "unconnected passive input";
  // sum.out is connected: not grey.
  EXPECT_NE(node_line(b.dot, "sum").find("BORDER=\"1\" TOOLTIP=\"output out (vtb.Scalar): a + b\">out</TD>"),
            std::string::npos)
      << node_line(b.dot, "sum");
}

TEST(BoardGraph, PassiveInputsAreMarked) {
  const Built b = build();
  const auto passive = edge_lines(b.dot, "offset", "sum");
  ASSERT_EQ(passive.size(), 1U);
  EXPECT_NE(passive[0].find("style=dashed"), std::string::npos) << passive[0];
  EXPECT_NE(passive[0].find("passive"), std::string::npos) << passive[0];
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{{"walk", "pass"}, {"sum", "detector"}}) {
    const auto trigger = edge_lines(b.dot, from, to);
    ASSERT_EQ(trigger.size(), 1U);
    EXPECT_EQ(trigger[0].find("dashed"), std::string::npos) << trigger[0];
  }
  const std::string sum = node_line(b.dot, "sum");
  EXPECT_NE(sum.find("<I>b</I>&#160;(passive)"), std::string::npos) << sum;
  EXPECT_EQ(sum.find("<I>a</I>"), std::string::npos) << sum;
  EXPECT_EQ(node(b.graph, "sum").inputs[1].kind, InputKind::kPassive);
}

TEST(BoardGraph, DisabledComponentsAreGreyed) {
  const Built b = build();
  EXPECT_FALSE(node(b.graph, "pass").enabled);
  EXPECT_TRUE(node(b.graph, "pass").bypass);
  EXPECT_FALSE(node(b.graph, "gain").enabled);
  EXPECT_FALSE(node(b.graph, "gain").bypass);
  const std::string grey = "BGCOLOR=\"" + std::string(disabled_fill_colour()) + "\"";
  EXPECT_NE(node_line(b.dot, "pass").find(grey), std::string::npos);
  EXPECT_NE(node_line(b.dot, "pass").find("disabled: passes its input through"), std::string::npos);
  EXPECT_NE(node_line(b.dot, "gain").find(grey), std::string::npos);
  EXPECT_NE(node_line(b.dot, "gain").find("<BR/>disabled</FONT>"), std::string::npos) << node_line(b.dot, "gain");
  // Edges to or from a disabled component without a bypass carry nothing and are grey; data still
  // flows through the bypassed one.
  EXPECT_NE(edge_lines(b.dot, "pass", "gain")[0].find("color=\"#9a9a9a\""), std::string::npos);
  EXPECT_NE(edge_lines(b.dot, "gain", "sum")[0].find("color=\"#9a9a9a\""), std::string::npos);
  EXPECT_EQ(edge_lines(b.dot, "walk", "pass")[0].find("color="), std::string::npos);
  EXPECT_EQ(edge_lines(b.dot, "offset", "sum")[0].find("color="), std::string::npos);
  for (const std::string enabled : {"walk", "offset", "sum", "detector"}) {
    EXPECT_TRUE(node(b.graph, enabled).enabled);
    EXPECT_EQ(node_line(b.dot, enabled).find(grey), std::string::npos) << enabled;
  }
  // Without the --set, gain is drawn in its kind's colour.
  const Built on = build({});
  EXPECT_TRUE(node(on.graph, "gain").enabled);
  EXPECT_NE(node_line(on.dot, "gain").find(std::string(kind_fill_colour(ComponentKind::kUtility))), std::string::npos);
}

TEST(BoardGraph, FillColourIsTheRegistryKind) {
  const Built b = build();
  EXPECT_EQ(node(b.graph, "detector").kind, ComponentKind::kPerception);
  EXPECT_EQ(node(b.graph, "walk").kind, ComponentKind::kUtility);
  EXPECT_NE(kind_fill_colour(ComponentKind::kPerception), kind_fill_colour(ComponentKind::kUtility));
  EXPECT_NE(node_line(b.dot, "detector").find("BGCOLOR=\"" + std::string(kind_fill_colour(ComponentKind::kPerception))),
            std::string::npos);
  EXPECT_NE(node_line(b.dot, "detector").find("test.detector · perception"), std::string::npos);
}

TEST(BoardGraph, BoardEventsAppearOnlyWhenConnected) {
  EXPECT_EQ(build().dot.find("\"board\""), std::string::npos);
  // board.events is an ordinary output: connected to something, the board's own component is drawn
  // (a "system" node: its type is not in the registry).
  const std::string yaml =
      "seed: 1\nduration: 1\ncomponents:\n  - name: log\n    type: test.event_sink\n"
      "connections:\n  - board.events -> log.in\n";
  const Board board(parse_scenario(yaml, "x.yaml"), registry());
  const BoardGraph g = board_graph(board, registry());
  ASSERT_EQ(g.nodes.size(), 2U);
  EXPECT_EQ(g.nodes[0].name, "board");
  EXPECT_EQ(g.nodes[0].kind, std::nullopt);
  const std::string dot = to_dot(g);
  EXPECT_NE(node_line(dot, "board").find("system.board · system"), std::string::npos) << dot;
  ASSERT_EQ(edge_lines(dot, "board", "log").size(), 1U) << dot;
  EXPECT_NE(edge_lines(dot, "board", "log")[0].find("label=\"vtb.Event\""), std::string::npos) << dot;
}

TEST(BoardGraph, NamesAreEscaped) {
  BoardGraph g;
  g.title = "a \"quoted\" <title>";
  g.nodes.push_back({"x<&>", "t.y", ComponentKind::kUtility, true, false, {}, {{"o\"ut", "vtb.Scalar", "d <b>", 1}}});
  const std::string dot = to_dot(g);
  EXPECT_NE(dot.find("label=\"a \\\"quoted\\\" <title>\""), std::string::npos) << dot;
  EXPECT_NE(dot.find("<B>x&lt;&amp;&gt;</B>"), std::string::npos) << dot;
  EXPECT_NE(dot.find(">o&quot;ut</TD>"), std::string::npos) << dot;
  EXPECT_NE(dot.find("d &lt;b&gt;"), std::string::npos) << dot;
}

}  // namespace
}  // namespace vtb
