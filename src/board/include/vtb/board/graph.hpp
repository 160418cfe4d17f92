#pragma once
// The component network of a built board, as a picture description: one node per component with
// its input and output ports, one edge per connection from an output port to an input port with
// the payload type it carries. board_graph() reads it off a Board (after the scenario's sections
// added the rover and the rest, and after --set / --ideal switched components off); to_dot()
// writes it as Graphviz DOT text, which experiment::network_svg() lays out as SVG.
//
// How the drawing reads (to_dot):
// - a node is a table: the component's name, its type and kind, then one row per port with the
//   inputs on the left and the outputs on the right (rankdir LR: data flows left to right);
// - the fill colour is the component's kind (kind_fill_colour); a disabled component is grey and
//   says "disabled" (with "passes its input through" where it has a bypass);
// - an edge is solid into a trigger input and dashed into a passive one, labelled with the
//   payload type name (vtb.LaserScan); passive input ports are written in italics with "(passive)";
//   an edge is grey where no data flows (an end is disabled without a bypass);
// - unconnected ports are drawn too, in grey.
// Boxes and edge labels use a monospace font (Courier): Graphviz measures text with its own font
// metrics, which are exact for monospace, so the boxes fit whichever monospace font shows them.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vtb/board/port.hpp"
#include "vtb/board/registry.hpp"

namespace vtb {

class Board;

struct GraphInput {
  std::string name;
  std::string type;  ///< payload type name ("vtb.LaserScan")
  InputKind kind = InputKind::kTrigger;
  std::string doc;
  bool connected = false;
};

struct GraphOutput {
  std::string name;
  std::string type;  ///< payload type name
  std::string doc;
  std::size_t subscribers = 0;  ///< connected inputs
};

struct GraphNode {
  std::string name;
  std::string type;
  /// The registry's kind of the type; nullopt for a type the registry does not know (the board's
  /// own event component, "system.board").
  std::optional<ComponentKind> kind;
  bool enabled = true;
  bool bypass = false;  ///< disabled, and forwards its inputs unchanged (a switched-off error model)
  std::vector<GraphInput> inputs;
  std::vector<GraphOutput> outputs;
};

struct GraphEdge {
  std::string producer, output;  ///< component and output port
  std::string consumer, input;   ///< component and input port
  std::string type;              ///< payload type name
  InputKind kind = InputKind::kTrigger;  ///< of the input
};

struct BoardGraph {
  std::string title;  ///< what the drawing shows (the scenario's file name and description)
  std::vector<GraphNode> nodes;  ///< in the board's execution order
  std::vector<GraphEdge> edges;  ///< grouped by consumer, in its input order
};

/// The network of `board`. Every component of the scenario is a node (in execution order); the
/// board's own event component ("board") only when something is connected to it.
[[nodiscard]] BoardGraph board_graph(const Board& board, const Registry& registry);

/// The kind as the drawing names it: "simulated sensor", "error model", ...; "system" for nullopt.
[[nodiscard]] std::string kind_name(std::optional<ComponentKind> kind);
/// The fill colour of a component of `kind` in the drawing ("#rrggbb").
[[nodiscard]] std::string_view kind_fill_colour(std::optional<ComponentKind> kind);
/// The fill colour of a disabled component.
[[nodiscard]] std::string_view disabled_fill_colour();

/// The graph as Graphviz DOT text (a digraph; see the header comment for how it reads).
[[nodiscard]] std::string to_dot(const BoardGraph& graph);

}  // namespace vtb
