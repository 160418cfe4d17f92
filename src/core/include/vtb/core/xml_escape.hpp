#pragma once
// Escaping text for XML and HTML (SVG plots, report pages, Graphviz HTML-like labels).

#include <string>
#include <string_view>

namespace vtb {

/// Escapes &, <, >, " and ' for XML text and attributes.
[[nodiscard]] std::string xml_escape(std::string_view text);

}  // namespace vtb
