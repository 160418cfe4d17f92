#include "vtb/board/frames.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <set>

#include "vtb/board/types.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/suggest.hpp"

namespace vtb {

using nlohmann::json;

namespace {

std::string joined(const std::vector<std::string>& names) {
  if (names.empty()) return "none";
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

bool same_transform(const Isometry3& a, const Isometry3& b) { return a.matrix() == b.matrix(); }

}  // namespace

void FrameTree::add(FrameLink link) {
  if (link.parent.empty() || link.child.empty()) {
    throw InputError(fmt::format("{}: a frame link needs a parent and a child frame (got '{}' -> '{}')",
                                 link.declared_by, link.parent, link.child));
  }
  if (link.parent == link.child) {
    throw InputError(fmt::format("{}: frame '{}' cannot be its own parent", link.declared_by, link.child));
  }
  if (const FrameLink* existing = link_to(link.child)) {
    if (existing->parent == link.parent && same_transform(existing->T_parent_child, link.T_parent_child)) return;
    throw InputError(fmt::format("frame '{}' is declared twice: by {} (parent '{}') and by {} (parent '{}'{})", link.child,
                                 existing->declared_by, existing->parent, link.declared_by, link.parent,
                                 existing->parent == link.parent ? ", another transform" : ""),
                     std::nullopt, "a frame has one parent and one mount; give the sensors distinct names");
  }
  // A cycle: the new parent lies below the new child.
  for (const FrameLink* up : chain_to_root(link.parent)) {
    if (up->parent == link.child) {
      throw InputError(fmt::format("{}: the link '{}' -> '{}' closes a cycle in the frame tree", link.declared_by,
                                   link.parent, link.child));
    }
  }
  by_child_[link.child] = links_.size();
  links_.push_back(std::move(link));
}

bool FrameTree::contains(std::string_view frame) const {
  if (by_child_.find(frame) != by_child_.end()) return true;
  return std::any_of(links_.begin(), links_.end(), [&](const FrameLink& l) { return l.parent == frame; });
}

const FrameLink* FrameTree::link_to(std::string_view frame) const {
  const auto it = by_child_.find(frame);
  return it == by_child_.end() ? nullptr : &links_[it->second];
}

std::vector<const FrameLink*> FrameTree::chain_to_root(std::string_view frame) const {
  std::vector<const FrameLink*> chain;
  for (const FrameLink* l = link_to(frame); l != nullptr; l = link_to(l->parent)) chain.push_back(l);
  return chain;
}

std::vector<std::string> FrameTree::frames() const {
  std::set<std::string> names;
  for (const auto& l : links_) {
    names.insert(l.parent);
    names.insert(l.child);
  }
  return {names.begin(), names.end()};
}

void FrameTree::throw_unknown(std::string_view frame) const {
  const std::vector<std::string> names = frames();
  throw InputError(fmt::format("frame '{}' is not in the frame tree (frames: {})", frame, joined(names)), std::nullopt,
                   names.empty() ? std::string("no component declared a frame; a sensor declares its mount")
                                 : suggestion_for(frame, names));
}

Isometry3 FrameTree::lookup(std::string_view target, std::string_view source) const {
  if (!contains(source)) throw_unknown(source);
  if (!contains(target)) throw_unknown(target);
  if (target == source) return Isometry3::Identity();
  const auto up_source = chain_to_root(source);
  const auto up_target = chain_to_root(target);
  // Steps from `start` up `chain` to `frame` (0: start itself), -1 if the chain does not pass it.
  auto steps_to = [](std::string_view start, const std::vector<const FrameLink*>& chain, std::string_view frame) {
    if (start == frame) return std::ptrdiff_t{0};
    for (std::size_t k = 0; k < chain.size(); ++k) {
      if (chain[k]->parent == frame) return static_cast<std::ptrdiff_t>(k) + 1;
    }
    return std::ptrdiff_t{-1};
  };
  // The nearest common ancestor: the first frame on the target's way up that the source's passes.
  std::ptrdiff_t target_steps = 0;
  std::ptrdiff_t source_steps = steps_to(source, up_source, target);
  while (source_steps < 0 && target_steps < static_cast<std::ptrdiff_t>(up_target.size())) {
    const std::string& ancestor = up_target[static_cast<std::size_t>(target_steps)]->parent;
    ++target_steps;
    source_steps = steps_to(source, up_source, ancestor);
  }
  if (source_steps < 0) {
    throw InputError(fmt::format("no fixed transform between frames '{}' and '{}': they lie in unconnected parts of "
                                 "the frame tree",
                                 target, source),
                     std::nullopt, "frames that move (odom in map, base_link in odom) are only in a recording's transforms");
  }
  // T_ancestor_frame down the chain, starting from the link next to the ancestor, so that a single
  // link comes back exactly as declared.
  auto from_ancestor = [](const std::vector<const FrameLink*>& chain, std::ptrdiff_t steps) {
    Isometry3 T = chain[static_cast<std::size_t>(steps - 1)]->T_parent_child;
    for (std::ptrdiff_t k = steps - 2; k >= 0; --k) T = T * chain[static_cast<std::size_t>(k)]->T_parent_child;
    return T;
  };
  if (target_steps == 0) return from_ancestor(up_source, source_steps);
  const Isometry3 T_ancestor_target = from_ancestor(up_target, target_steps);
  if (source_steps == 0) return T_ancestor_target.inverse();
  return T_ancestor_target.inverse() * from_ancestor(up_source, source_steps);
}

json FrameTree::to_json() const {
  json out = json::array();
  for (const auto& l : links_) {
    const Vec3 t = l.T_parent_child.translation();
    const Mat3 R = l.T_parent_child.linear();
    json rotation = json::array();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) rotation.push_back(R(r, c));
    }
    out.push_back({{"parent", l.parent},
                   {"child", l.child},
                   {"translation", {t.x(), t.y(), t.z()}},
                   {"rotation", rotation},
                   {"declared_by", l.declared_by}});
  }
  return out;
}

FrameTree FrameTree::from_json(const json& links, const std::string& declared_by) {
  if (!links.is_array()) throw InputError(fmt::format("{}: the frame links must be a JSON array", declared_by));
  FrameTree tree;
  for (const auto& j : links) {
    FrameLink l;
    const json& parent = json_member(j, "parent");
    const json& child = json_member(j, "child");
    const json& t = json_member(j, "translation");
    const json& r = json_member(j, "rotation");
    if (!parent.is_string() || !child.is_string() || !t.is_array() || t.size() != 3 || !r.is_array() || r.size() != 9) {
      throw InputError(fmt::format("{}: a frame link needs parent, child (strings), translation (3 numbers) and "
                                   "rotation (9 numbers, row-major)",
                                   declared_by));
    }
    l.parent = parent.get<std::string>();
    l.child = child.get<std::string>();
    for (int k = 0; k < 3; ++k) l.T_parent_child.translation()[k] = t[static_cast<std::size_t>(k)].get<double>();
    for (int k = 0; k < 9; ++k) l.T_parent_child.linear()(k / 3, k % 3) = r[static_cast<std::size_t>(k)].get<double>();
    l.declared_by = declared_by;
    tree.add(std::move(l));
  }
  return tree;
}

const Isometry3& FrameLookup::T_target(const FrameTree& tree, Frame source) {
  for (const auto& [frame, T] : cache_) {
    if (frame == source) return T;
  }
  cache_.emplace_back(source, tree.lookup(target_, source.name()));
  return cache_.back().second;
}

}  // namespace vtb
