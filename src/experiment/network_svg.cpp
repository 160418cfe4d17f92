#include "vtb/experiment/network_svg.hpp"

#include <gvc.h>
#include <gvplugin.h>

#include <fmt/format.h>

#include <cctype>
#include <memory>
#include <mutex>

#include "vtb/core/error.hpp"

// The two Graphviz plugins vtb needs, linked in (libgvplugin_dot_layout, libgvplugin_core) and
// handed to the context as built-ins, so nothing is loaded from the plugin configuration.
extern "C" {
extern gvplugin_library_t gvplugin_dot_layout_LTX_library;
extern gvplugin_library_t gvplugin_core_LTX_library;
}

namespace vtb::experiment {
namespace {

// Graphviz keeps global state (error handler, caches): one layout at a time.
std::mutex graphviz_mutex;
std::string* graphviz_messages = nullptr;  // guarded by graphviz_mutex

int collect_message(char* message) {
  if (graphviz_messages != nullptr && message != nullptr) *graphviz_messages += message;
  return 0;
}

struct ContextDeleter {
  void operator()(GVC_t* gvc) const { gvFreeContext(gvc); }
};
struct GraphDeleter {
  void operator()(Agraph_t* g) const { agclose(g); }
};

GVC_t* new_context() {
  static lt_symlist_t builtins[] = {
      {"gvplugin_dot_layout_LTX_library", &gvplugin_dot_layout_LTX_library},
      {"gvplugin_core_LTX_library", &gvplugin_core_LTX_library},
      {nullptr, nullptr},
  };
  return gvContextPlugins(builtins, 0);
}

/// From `<svg` on: drops the XML prolog, the DOCTYPE (it names an external DTD) and the comments
/// Graphviz writes before the root element.
std::string svg_element(std::string_view svg) {
  const auto start = svg.find("<svg");
  if (start == std::string_view::npos) throw RuntimeError("Graphviz wrote no <svg> element");
  return std::string(svg.substr(start));
}

}  // namespace

std::string dot_to_svg(std::string_view dot) {
  const std::lock_guard lock(graphviz_mutex);
  std::string messages;
  graphviz_messages = &messages;
  const agusererrf previous = agseterrf(collect_message);
  struct Restore {
    agusererrf previous;
    ~Restore() {
      agseterrf(previous);
      graphviz_messages = nullptr;
    }
  } restore{previous};
  const auto fail = [&](std::string_view what) {
    while (!messages.empty() && std::isspace(static_cast<unsigned char>(messages.back()))) messages.pop_back();
    return RuntimeError(fmt::format("drawing the component network: {}{}", what, messages.empty() ? "" : ": " + messages));
  };

  const std::unique_ptr<GVC_t, ContextDeleter> gvc(new_context());
  if (!gvc) throw fail("no Graphviz context");
  const std::string text(dot);
  const std::unique_ptr<Agraph_t, GraphDeleter> graph(agmemread(text.c_str()));
  if (!graph) throw fail("Graphviz could not read the graph");
  if (gvLayout(gvc.get(), graph.get(), "dot") != 0) throw fail("the Graphviz layout failed");
  char* data = nullptr;
  unsigned int length = 0;
  const int rendered = gvRenderData(gvc.get(), graph.get(), "svg", &data, &length);
  std::string svg = rendered == 0 && data != nullptr ? std::string(data, length) : std::string();
  gvFreeRenderData(data);
  gvFreeLayout(gvc.get(), graph.get());
  if (rendered != 0) throw fail("the Graphviz SVG renderer failed");
  return svg_element(svg);
}

std::string network_svg(const BoardGraph& graph) { return dot_to_svg(to_dot(graph)); }

}  // namespace vtb::experiment
