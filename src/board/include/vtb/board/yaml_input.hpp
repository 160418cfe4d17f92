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

#include <cstddef>
#include <string>
#include <yaml-cpp/yaml.h>

namespace vtb {

/// Nodes that aliases may expand to in one document, in total.
inline constexpr std::size_t kMaxYamlAliasNodes = 100000;
/// Levels of nesting (sequences and mappings inside each other) in one document.
inline constexpr int kMaxYamlDepth = 100;

/// The first document of `text` as a YAML node, checked as above. A syntax error, a duplicate key
/// or a limit is an InputError at `path`:line:column.
[[nodiscard]] YAML::Node load_yaml(const std::string& text, const std::string& path);

}  // namespace vtb
