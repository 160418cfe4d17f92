#pragma once
// The drawing of a component network (vtb::BoardGraph) as SVG, laid out in-process by Graphviz's
// library (gvc/cgraph, the "dot" layout with the built-in SVG renderer; no `dot` program, no
// plugin configuration, no system fonts: text is measured with Graphviz's own font metrics, so the
// same graph gives the same picture on every machine).
//
// The SVG is self-contained (no external references, no scripts, no XML prolog or DOCTYPE), so it
// can be written as a file or placed inline in an HTML page (report.html). Node and port
// tooltips carry the types and docs.

#include <string>
#include <string_view>

#include "vtb/board/graph.hpp"

namespace vtb::experiment {

/// Lays out `graph` (vtb::to_dot) and returns the SVG text. Throws RuntimeError when Graphviz fails.
[[nodiscard]] std::string network_svg(const BoardGraph& graph);

/// Lays out DOT text and returns the self-contained SVG (as network_svg). Throws RuntimeError.
[[nodiscard]] std::string dot_to_svg(std::string_view dot);

}  // namespace vtb::experiment
