#include "vtb/board/yaml_input.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <functional>
#include <istream>
#include <streambuf>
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

/// Hands the entries of the list under one top-level key of a block mapping to a callback as they
/// are parsed (load_yaml_streaming), and notes the bytes the list spans so that the tree can be
/// built without them. Every event goes to the checker first.
class ListStreamer final : public YAML::EventHandler {
 public:
  ListStreamer(YamlChecker& checker, std::string_view key, const std::function<void(const YamlLite&)>& on_entry)
      : checker_(checker), key_(key), on_entry_(on_entry) {}

  void OnDocumentStart(const YAML::Mark& mark) override { checker_.OnDocumentStart(mark); }
  void OnDocumentEnd() override {
    checker_.OnDocumentEnd();
    if (phase_ == Phase::kListDone) phase_ = Phase::kDone;  // the list ran to the end of the document
  }
  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    checker_.OnNull(mark, anchor);
    leaf(mark, anchor, YamlLite::Kind::kNull, false, std::string());
  }
  void OnScalar(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor, const std::string& value) override {
    checker_.OnScalar(mark, tag, anchor, value);
    leaf(mark, anchor, YamlLite::Kind::kScalar, tag == "!", value);
  }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    checker_.OnAlias(mark, anchor);
    if (depth_ >= 2 && phase_ == Phase::kInList) abandoned_ = true;
    leaf(mark, 0, YamlLite::Kind::kNull, false, std::string());
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value style) override {
    checker_.OnSequenceStart(mark, tag, anchor, style);
    open(mark, anchor, YamlLite::Kind::kSequence, style);
  }
  void OnSequenceEnd() override {
    checker_.OnSequenceEnd();
    close();
  }
  void OnMapStart(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value style) override {
    checker_.OnMapStart(mark, tag, anchor, style);
    open(mark, anchor, YamlLite::Kind::kMap, style);
  }
  void OnMapEnd() override {
    checker_.OnMapEnd();
    close();
  }

  /// Whether the list went to the callback; then [begin, end) of `text` is the list's text.
  [[nodiscard]] bool streamed(const std::string& text, std::size_t& begin, std::size_t& end) const {
    if (!root_block_map_ || abandoned_ || phase_ != Phase::kDone) return false;
    // yaml-cpp's marks count the bytes it decoded: streamed only for UTF-8 text without a
    // byte-order mark (not UTF-16/32, which start with a zero byte or 0xFE/0xFF).
    const auto byte = [&](std::size_t i) { return i < text.size() ? static_cast<unsigned char>(text[i]) : 0x20U; };
    if (text.starts_with("\xEF\xBB\xBF") || byte(0) == 0 || byte(1) == 0 || byte(0) >= 0xFE) return false;
    begin = begin_;
    end = end_ == std::string::npos ? text.size() : end_;
    // The marks count bytes of the text as given (a byte-order mark would shift them): the list
    // starts with its first '-' or its '[', and the key after it is a key of the same mapping.
    if (begin >= end || end > text.size() || (text[begin] != '-' && text[begin] != '[')) return false;
    return end_ == std::string::npos || end_column_ == key_column_;
  }

 private:
  enum class Phase : std::uint8_t { kBefore, kAwaitValue, kInList, kListDone, kDone, kNotStreamed };

  static YamlLite node(const YAML::Mark& mark, YamlLite::Kind kind, bool quoted, std::string scalar) {
    YamlLite n;
    n.kind = kind;
    n.quoted = quoted;
    n.line = mark.line + 1;
    n.column = mark.column + 1;
    n.scalar = std::move(scalar);
    return n;
  }

  /// A complete node inside the list: into its parent, or to the callback when it is an entry.
  void add(YamlLite&& n) {
    if (stack_.empty()) {
      on_entry_(n);
    } else {
      stack_.back().items.push_back(std::move(n));
    }
  }

  /// A complete node directly in the root mapping (a key or a value).
  void root_child_done() { expect_key_ = !expect_key_; }

  void leaf(const YAML::Mark& mark, YAML::anchor_t anchor, YamlLite::Kind kind, bool quoted, const std::string& value) {
    if (depth_ == 1) {
      if (expect_key_) {
        if (phase_ == Phase::kListDone) {
          end_ = static_cast<std::size_t>(mark.pos);
          end_column_ = mark.column;
          phase_ = Phase::kDone;
        }
        if (phase_ == Phase::kBefore && kind == YamlLite::Kind::kScalar && value == key_) {
          phase_ = Phase::kAwaitValue;
          key_column_ = mark.column;
        }
      } else if (phase_ == Phase::kAwaitValue) {
        phase_ = Phase::kNotStreamed;  // a scalar or null: the tree holds it
      }
      root_child_done();
      return;
    }
    if (depth_ < 2 || phase_ != Phase::kInList || abandoned_) return;
    if (anchor != 0) {
      abandoned_ = true;
      return;
    }
    add(node(mark, kind, quoted, value));
  }

  void open(const YAML::Mark& mark, YAML::anchor_t anchor, YamlLite::Kind kind, YAML::EmitterStyle::value style) {
    const int at = depth_++;
    if (at == 0) {
      root_block_map_ = kind == YamlLite::Kind::kMap && style == YAML::EmitterStyle::Block;
      return;
    }
    if (at == 1) {
      if (phase_ == Phase::kAwaitValue) {
        if (kind == YamlLite::Kind::kSequence && anchor == 0) {
          phase_ = Phase::kInList;
          begin_ = static_cast<std::size_t>(mark.pos);
        } else {
          phase_ = Phase::kNotStreamed;
        }
      }
      return;
    }
    if (phase_ != Phase::kInList || abandoned_) return;
    if (anchor != 0) {
      abandoned_ = true;
      return;
    }
    stack_.push_back(node(mark, kind, false, std::string()));
  }

  void close() {
    const int at = --depth_;
    if (at == 1) {
      if (phase_ == Phase::kInList) phase_ = Phase::kListDone;
      root_child_done();
      return;
    }
    if (at < 2 || phase_ != Phase::kInList || abandoned_) return;
    YamlLite done = std::move(stack_.back());
    stack_.pop_back();
    add(std::move(done));
  }

  YamlChecker& checker_;
  std::string_view key_;
  const std::function<void(const YamlLite&)>& on_entry_;
  int depth_ = 0;  // open sequences and mappings
  bool root_block_map_ = false;
  bool expect_key_ = true;  // in the root mapping
  bool abandoned_ = false;  // an anchor or alias in the list: the tree must hold it
  Phase phase_ = Phase::kBefore;
  std::size_t begin_ = 0;
  std::size_t end_ = std::string::npos;  // npos: to the end of the text
  int key_column_ = -1;
  int end_column_ = -1;
  std::vector<YamlLite> stack_;  // the open nodes of the entry being read
};

/// An input stream over a string without copying it (a scenario may be tens of MB).
class StringView final : public std::streambuf {
 public:
  explicit StringView(const std::string& text) {
    char* begin = const_cast<char*>(text.data());  // only read: std::streambuf wants char*
    setg(begin, begin, begin + text.size());
  }
};

/// yaml-cpp's tree of the first document of `text`.
YAML::Node load_tree(const std::string& text) {
  StringView view(text);
  std::istream stream(&view);
  return YAML::Load(stream);
}

/// Runs `load` and turns yaml-cpp's syntax errors into InputErrors at `path`:line:column.
template <typename Load>
auto with_yaml_errors(const std::string& text, const std::string& path, Load&& load) {
  try {
    return load();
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

}  // namespace

YAML::Node load_yaml(const std::string& text, const std::string& path) {
  return with_yaml_errors(text, path, [&] {
    {
      StringView view(text);
      std::istream stream(&view);
      YAML::Parser parser(stream);
      YamlChecker checker(path);
      parser.HandleNextDocument(checker);
    }
    return load_tree(text);
  });
}

StreamedYaml load_yaml_streaming(const std::string& text, const std::string& path, std::string_view key,
                                 const std::function<void(const YamlLite&)>& on_entry) {
  return with_yaml_errors(text, path, [&] {
    std::size_t begin = 0;
    std::size_t end = 0;
    bool streamed = false;
    {
      StringView view(text);
      std::istream stream(&view);
      YAML::Parser parser(stream);
      YamlChecker checker(path);
      ListStreamer streamer(checker, key, on_entry);
      parser.HandleNextDocument(streamer);
      streamed = streamer.streamed(text, begin, end);
    }
    if (!streamed) return StreamedYaml{load_tree(text), false};
    // The same text with the list blanked out (line breaks kept, so every other node keeps its
    // line and column): the key reads as null in the tree.
    std::string rest = text;
    for (std::size_t i = begin; i < end; ++i) {
      if (rest[i] != '\n' && rest[i] != '\r') rest[i] = ' ';
    }
    return StreamedYaml{load_tree(rest), true};
  });
}

const YamlLite* YamlLite::find(std::string_view key) const {
  if (kind != Kind::kMap) return nullptr;
  for (std::size_t i = 0; i + 1 < items.size(); i += 2) {
    if (items[i].kind == Kind::kScalar && items[i].scalar == key) return &items[i + 1];
  }
  return nullptr;
}

YamlLite to_lite(const YAML::Node& node) {
  YamlLite n;
  const YAML::Mark mark = node.Mark();
  if (!mark.is_null()) {
    n.line = mark.line + 1;
    n.column = mark.column + 1;
  }
  switch (node.Type()) {
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined:
      break;
    case YAML::NodeType::Scalar:
      n.kind = YamlLite::Kind::kScalar;
      n.quoted = node.Tag() == "!";
      n.scalar = node.Scalar();
      break;
    case YAML::NodeType::Sequence:
      n.kind = YamlLite::Kind::kSequence;
      for (const auto& item : node) n.items.push_back(to_lite(item));
      break;
    case YAML::NodeType::Map:
      n.kind = YamlLite::Kind::kMap;
      for (auto it = node.begin(); it != node.end(); ++it) {
        n.items.push_back(to_lite(it->first));
        n.items.push_back(to_lite(it->second));
      }
      break;
  }
  return n;
}

}  // namespace vtb
