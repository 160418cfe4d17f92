#pragma once
// YAML input with bounded resources: every YAML file vtb reads (scenarios, `--set` values, sweep
// specs, landmark files, maps) is loaded through load_yaml, which checks the document in one
// streaming pass before it becomes a tree:
//   - no mapping has the same key twice (YAML says keys are unique; yaml-cpp would silently use
//     the first one): an error at the second key, naming the line of the first;
//   - aliases expand to at most kMaxYamlAliasNodes nodes in total, so that ten levels of ten
//     aliases (a 1 kB file that expands to 10^10 nodes) cannot exhaust memory when a value is
//     converted (yaml_to_json) or quoted; an alias inside its own anchor is refused;
//   - nesting is at most kMaxYamlDepth levels deep (counting through aliases);
//   - every mapping key is a scalar (a list, mapping, alias or empty key has no name to read).
// load_yaml_streaming does the same and hands one top-level list (a scenario's schedule) over
// entry by entry instead of putting it into the tree.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>
#include <yaml-cpp/yaml.h>

namespace vtb {

/// Nodes that aliases may expand to in one document, in total.
inline constexpr std::size_t kMaxYamlAliasNodes = 100000;
/// Levels of nesting (sequences and mappings inside each other) in one document.
inline constexpr int kMaxYamlDepth = 100;

/// The first document of `text` as a YAML node, checked as above. A syntax error, a duplicate key
/// or a limit is an InputError at `path`:line:column.
[[nodiscard]] YAML::Node load_yaml(const std::string& text, const std::string& path);

/// A YAML node on its own, read from the event stream: for lists whose entries may number in the
/// millions (a scenario's schedule), where yaml-cpp's tree would cost ~100 bytes per byte of YAML.
struct YamlLite {
  enum class Kind : std::uint8_t { kNull, kScalar, kSequence, kMap };
  Kind kind = Kind::kNull;
  bool quoted = false;  ///< a scalar written in quotes (yaml-cpp's non-specific tag "!")
  int line = 0;         ///< 1-based
  int column = 0;       ///< 1-based
  std::string scalar;
  std::vector<YamlLite> items;  ///< a sequence's elements; a mapping's keys and values, alternating

  [[nodiscard]] bool is_map() const { return kind == Kind::kMap; }
  [[nodiscard]] bool is_scalar() const { return kind == Kind::kScalar; }
  /// The value of `key` in a mapping, or nullptr.
  [[nodiscard]] const YamlLite* find(std::string_view key) const;
};

/// The same node as a YamlLite (for a list that load_yaml_streaming left in the tree).
[[nodiscard]] YamlLite to_lite(const YAML::Node& node);

/// load_yaml, except that the entries of the list under the top-level key `key` are handed to
/// `on_entry` one at a time as they are parsed and left out of the tree (where `key` reads as
/// null). That is done when the document is a block mapping and the list holds no anchor or alias;
/// otherwise the list stays in the tree, nothing was handed over (or the caller must forget what
/// was: `on_entry` may have run for the entries before an anchor), and the result says so.
struct StreamedYaml {
  YAML::Node root;
  bool streamed = false;  ///< the entries went to on_entry, not into the tree
};
[[nodiscard]] StreamedYaml load_yaml_streaming(const std::string& text, const std::string& path, std::string_view key,
                                               const std::function<void(const YamlLite&)>& on_entry);

}  // namespace vtb
