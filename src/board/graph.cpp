#include "vtb/board/graph.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include "vtb/board/board.hpp"
#include "vtb/core/xml_escape.hpp"

namespace vtb {
namespace {

constexpr std::string_view kDisabledFill = "#eeeeee";
constexpr std::string_view kDisabledText = "#9a9a9a";
constexpr std::string_view kUnconnectedText = "#8a8a8a";
constexpr std::string_view kEdgeColour = "#444444";

GraphNode node_of(const Component& c, const Registry& registry) {
  GraphNode node{c.name(), c.type(), registry.kind_of(c.type()), c.enabled(), !c.enabled() && c.has_bypass(), {}, {}};
  for (const auto& in : c.inputs())
    node.inputs.push_back({in->name(), in->type().name, in->kind(), in->doc(), in->connected()});
  for (const auto& out : c.outputs())
    node.outputs.push_back({out->name(), out->type().name, out->doc(), out->subscribers().size()});
  return node;
}

std::string graph_title(const Scenario& scenario) {
  std::string title = std::filesystem::path(scenario.path).filename().string();
  if (!scenario.description.empty()) title += " — " + scenario.description;
  return title;
}

/// A double-quoted DOT string.
std::string dot_string(std::string_view text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c == '\n' ? ' ' : c;
  }
  return out + "\"";
}

/// "sim.laser_2d · simulated sensor"
std::string kind_label(const GraphNode& node) { return node.type + " · " + kind_name(node.kind); }

std::string input_cell(const GraphInput& in, std::size_t index, bool node_enabled) {
  const bool grey = !in.connected || !node_enabled;
  std::string text = xml_escape(in.name);
  if (in.kind == InputKind::kPassive) text = "<I>" + text + "</I>&#160;(passive)";
  if (grey) text = fmt::format("<FONT COLOR=\"{}\">{}</FONT>", node_enabled ? kUnconnectedText : kDisabledText, text);
  return fmt::format("<TD PORT=\"i{}\" ALIGN=\"LEFT\" BGCOLOR=\"white\" BORDER=\"1\" TOOLTIP=\"{}\">{}</TD>", index,
                     xml_escape(fmt::format("input {} ({}, {}): {}", in.name, in.type,
                                             in.kind == InputKind::kPassive ? "passive" : "trigger", in.doc)),
                     text);
}

std::string output_cell(const GraphOutput& out, std::size_t index, bool node_enabled) {
  const bool grey = out.subscribers == 0 || !node_enabled;
  std::string text = xml_escape(out.name);
  if (grey) text = fmt::format("<FONT COLOR=\"{}\">{}</FONT>", node_enabled ? kUnconnectedText : kDisabledText, text);
  return fmt::format("<TD PORT=\"o{}\" ALIGN=\"RIGHT\" BGCOLOR=\"white\" BORDER=\"1\" TOOLTIP=\"{}\">{}</TD>", index,
                     xml_escape(fmt::format("output {} ({}): {}", out.name, out.type, out.doc)), text);
}

std::string node_label(const GraphNode& node) {
  const std::string_view fill = node.enabled ? kind_fill_colour(node.kind) : kDisabledFill;
  const std::string_view text_colour = node.enabled ? std::string_view("#111111") : kDisabledText;
  std::string label = fmt::format(
      "<TABLE BORDER=\"1\" CELLBORDER=\"0\" CELLSPACING=\"2\" CELLPADDING=\"2\" BGCOLOR=\"{}\" COLOR=\"{}\">", fill,
      node.enabled ? "#555555" : kDisabledText);
  label += fmt::format("<TR><TD COLSPAN=\"2\"><FONT COLOR=\"{}\"><B>{}</B></FONT></TD></TR>", text_colour,
                       xml_escape(node.name));
  std::string sub = xml_escape(kind_label(node));
  if (!node.enabled) sub += node.bypass ? "<BR/>disabled: passes its input through" : "<BR/>disabled";
  label += fmt::format("<TR><TD COLSPAN=\"2\"><FONT POINT-SIZE=\"8\" COLOR=\"{}\">{}</FONT></TD></TR>",
                       node.enabled ? std::string_view("#333333") : kDisabledText, sub);
  const std::size_t rows = std::max(node.inputs.size(), node.outputs.size());
  for (std::size_t r = 0; r < rows; ++r) {
    label += "<TR>";
    label += r < node.inputs.size() ? input_cell(node.inputs[r], r, node.enabled) : "<TD></TD>";
    label += r < node.outputs.size() ? output_cell(node.outputs[r], r, node.enabled) : "<TD></TD>";
    label += "</TR>";
  }
  return label + "</TABLE>";
}

template <class Port>
std::size_t port_index(const std::vector<Port>& ports, std::string_view name) {
  const auto it = std::find_if(ports.begin(), ports.end(), [&](const Port& p) { return p.name == name; });
  return static_cast<std::size_t>(it - ports.begin());
}

const GraphNode* find_node(const BoardGraph& graph, std::string_view name) {
  const auto it = std::find_if(graph.nodes.begin(), graph.nodes.end(), [&](const GraphNode& n) { return n.name == name; });
  return it == graph.nodes.end() ? nullptr : &*it;
}

std::string edge_line(const BoardGraph& graph, const GraphEdge& e) {
  const GraphNode* from = find_node(graph, e.producer);
  const GraphNode* to = find_node(graph, e.consumer);
  // Data flows unless an end is switched off without a bypass.
  const auto passes = [](const GraphNode* n) { return n != nullptr && (n->enabled || n->bypass); };
  const bool live = passes(from) && passes(to);
  const std::size_t out = from ? port_index(from->outputs, e.output) : 0;
  const std::size_t in = to ? port_index(to->inputs, e.input) : 0;
  const std::string tooltip = fmt::format("{}.{} -> {}.{} ({}, {})", e.producer, e.output, e.consumer, e.input, e.type,
                                          e.kind == InputKind::kPassive ? "passive" : "trigger");
  return fmt::format("  {}:o{}:e -> {}:i{}:w [label={}, tooltip={}{}{}];\n", dot_string(e.producer), out,
                     dot_string(e.consumer), in, dot_string(e.type), dot_string(tooltip),
                     e.kind == InputKind::kPassive ? ", style=dashed" : "",
                     live ? "" : fmt::format(", color=\"{0}\", fontcolor=\"{0}\"", kDisabledText));
}

}  // namespace

std::string kind_name(std::optional<ComponentKind> kind) {
  std::string name = kind ? std::string(to_string(*kind)) : std::string("system");
  std::replace(name.begin(), name.end(), '_', ' ');
  return name;
}

std::string_view kind_fill_colour(std::optional<ComponentKind> kind) {
  if (!kind) return "#ffffff";
  switch (*kind) {
    case ComponentKind::kSimulatedSensor: return "#cfe2f3";
    case ComponentKind::kRealSensor: return "#a4c2f4";
    case ComponentKind::kVirtualSensor: return "#d9d2e9";
    case ComponentKind::kErrorModel: return "#fce5cd";
    case ComponentKind::kPerception: return "#d9ead3";
    case ComponentKind::kLocalization: return "#f4cccc";
    case ComponentKind::kExperiment: return "#fff2cc";
    case ComponentKind::kSimulation: return "#d0e0e3";
    case ComponentKind::kUtility: return "#ffffff";
  }
  return "#ffffff";
}

std::string_view disabled_fill_colour() { return kDisabledFill; }

BoardGraph board_graph(const Board& board, const Registry& registry) {
  BoardGraph graph;
  graph.title = graph_title(board.scenario());
  for (const Component* c : board.order()) {
    const bool wired = std::any_of(c->outputs().begin(), c->outputs().end(),
                                   [](const auto& out) { return !out->subscribers().empty(); }) ||
                       std::any_of(c->inputs().begin(), c->inputs().end(), [](const auto& in) { return in->connected(); });
    if (c == &board.events() && !wired) continue;
    graph.nodes.push_back(node_of(*c, registry));
    for (const auto& in : c->inputs()) {
      if (!in->connected()) continue;
      graph.edges.push_back(
          {in->source()->owner().name(), in->source()->name(), c->name(), in->name(), in->type().name, in->kind()});
    }
  }
  return graph;
}

std::string to_dot(const BoardGraph& graph) {
  std::string dot = "digraph vtb_board {\n";
  dot += fmt::format("  graph [rankdir=LR, label={}, labelloc=t, fontname=\"Helvetica\", fontsize=12, nodesep=0.25, "
                     "ranksep=0.6];\n",
                     dot_string(graph.title));
  dot += "  node [shape=plain, fontname=\"Courier\", fontsize=10];\n";
  dot += fmt::format("  edge [fontname=\"Courier\", fontsize=8, arrowsize=0.7, color=\"{0}\", fontcolor=\"{0}\"];\n",
                     kEdgeColour);
  for (const auto& node : graph.nodes) {
    dot += fmt::format("  {} [label=<{}>, tooltip={}];\n", dot_string(node.name), node_label(node),
                       dot_string(node.name + " (" + node.type + ")"));
  }
  for (const auto& e : graph.edges) dot += edge_line(graph, e);
  return dot + "}\n";
}

}  // namespace vtb
