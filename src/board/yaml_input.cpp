#include "vtb/board/yaml_input.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <sstream>
#include <string_view>
#include <unordered_map>
#include <vector>
#include <yaml-cpp/eventhandler.h>

#include "vtb/core/error.hpp"
#include "vtb/core/excerpt.hpp"

namespace vtb {
namespace {

/// The streaming check: node counts and heights per anchor, keys per open mapping.
class YamlChecker final : public YAML::EventHandler {
 public:
  explicit YamlChecker(const std::string& path) : path_(path) {}

  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override { leaf(mark, anchor, nullptr); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor, const std::string& value) override {
    leaf(mark, anchor, &value);
  }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    if (anchor >= anchors_.size() || !anchors_[anchor].complete) {
      fail(mark, "an alias refers to its own anchor (a recursive structure)",
           "an alias (*name) may only refer to an anchor (&name) whose node is complete");
    }
    const Anchored& a = anchors_[anchor];
    alias_nodes_ += a.nodes;
    if (alias_nodes_ > kMaxYamlAliasNodes) {
      fail(mark, fmt::format("aliases expand to more than {} nodes in this document", kMaxYamlAliasNodes),
           "write the values out, or use fewer nested aliases (*name)");
    }
    check_depth(mark, static_cast<int>(open_.size()) + a.height);
    child_done(mark, a.nodes, a.height, nullptr);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor, YAML::EmitterStyle::value) override {
    open(mark, anchor, false);
  }
  void OnSequenceEnd() override { close(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor, YAML::EmitterStyle::value) override {
    open(mark, anchor, true);
  }
  void OnMapEnd() override { close(); }

 private:
  struct Anchored {
    std::size_t nodes = 0;
    int height = 0;
    bool complete = false;
  };
  struct Open {
    YAML::Mark mark;
    YAML::anchor_t anchor = 0;
    bool map = false;
    bool expect_key = true;
    std::size_t nodes = 1;  // itself and what it holds (aliases expanded), saturating
    int height = 1;
    std::unordered_map<std::string, int> key_lines;  // of a mapping: key -> line of its first use
  };

  [[noreturn]] void fail(const YAML::Mark& mark, const std::string& message, std::string suggestion = {}) const {
    throw InputError(message, SourceLocation{path_, mark.line + 1, mark.column + 1}, std::move(suggestion));
  }

  void check_depth(const YAML::Mark& mark, int depth) const {
    if (depth > kMaxYamlDepth) {
      fail(mark, fmt::format("the YAML is nested more than {} levels deep", kMaxYamlDepth),
           "flatten the structure; no vtb input needs this depth");
    }
  }

  void begin_anchor(YAML::anchor_t anchor) {
    if (anchor == 0) return;
    if (anchor >= anchors_.size()) anchors_.resize(anchor + 1);
    anchors_[anchor] = Anchored{};
  }
  void end_anchor(YAML::anchor_t anchor, std::size_t nodes, int height) {
    if (anchor == 0) return;
    anchors_[anchor] = Anchored{nodes, height, true};
  }

  void leaf(const YAML::Mark& mark, YAML::anchor_t anchor, const std::string* scalar) {
    begin_anchor(anchor);
    end_anchor(anchor, 1, 0);
    child_done(mark, 1, 0, scalar);
  }

  void open(const YAML::Mark& mark, YAML::anchor_t anchor, bool map) {
    begin_anchor(anchor);
    check_depth(mark, static_cast<int>(open_.size()) + 1);
    Open o;
    o.mark = mark;
    o.anchor = anchor;
    o.map = map;
    open_.push_back(std::move(o));
  }

  void close() {
    Open o = std::move(open_.back());
    open_.pop_back();
    end_anchor(o.anchor, o.nodes, o.height);
    child_done(o.mark, o.nodes, o.height, nullptr);
  }

  /// A complete node (of `nodes` nodes when expanded, `height` levels) inside the innermost open one.
  void child_done(const YAML::Mark& mark, std::size_t nodes, int height, const std::string* scalar) {
    if (open_.empty()) return;
    Open& parent = open_.back();
    parent.nodes = std::min(parent.nodes + nodes, kMaxYamlAliasNodes + 1);
    parent.height = std::max(parent.height, height + 1);
    if (!parent.map) return;
    if (parent.expect_key && scalar == nullptr) {
      // `? [a, b]: c`, `{[x]: 1}`, `*alias : 1`, `: 1`: vtb's keys are names, and a non-scalar key
      // cannot be read as one (yaml-cpp would throw a conversion error without a place).
      fail(mark, "a mapping key must be a plain name, not a list, a mapping, an alias or empty",
           "write the key as text before ':'");
    }
    if (parent.expect_key) {
      const auto [it, inserted] = parent.key_lines.emplace(*scalar, mark.line + 1);
      if (!inserted) {
        fail(mark, fmt::format("duplicate key {} in a mapping (first at line {})", quote_excerpt(*scalar), it->second),
             "keys of a mapping must be unique; remove or rename one of them");
      }
    }
    parent.expect_key = !parent.expect_key;
  }

  const std::string& path_;
  std::vector<Open> open_;
  std::vector<Anchored> anchors_;
  std::size_t alias_nodes_ = 0;
};

}  // namespace

YAML::Node load_yaml(const std::string& text, const std::string& path) {
  try {
    {
      std::istringstream stream(text);
      YAML::Parser parser(stream);
      YamlChecker checker(path);
      parser.HandleNextDocument(checker);
    }
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    // An error found at the end of the file (an unclosed bracket or quote) belongs to the last
    // line with text on it, not to the empty line after it.
    int line = e.mark.line + 1;
    int column = e.mark.column + 1;
    const int lines = static_cast<int>(std::count(text.begin(), text.end(), '\n')) + (text.ends_with('\n') ? 0 : 1);
    if (line > lines) {
      line = lines;
      column = 0;
    }
    std::string message = "YAML syntax error: ";
    message += e.msg;
    throw InputError(message, SourceLocation{path, line, column},
                     "check indentation, colons and quotes on this line and the one before");
  }
}

}  // namespace vtb
