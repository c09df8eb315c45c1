#include "canopy/engine/tree_view.h"

#include <fmt/format.h>

#include <algorithm>
#include <string_view>
#include <tuple>

namespace canopy::engine {

TreeView::TreeView(Tree& tree, std::FILE* out, bool in_place,
                   std::chrono::milliseconds min_interval)
    : tree_(tree), out_(out), in_place_(in_place), min_interval_(min_interval) {
  shown_.assign(tree.size(), NodeStatus::Idle);
  depth_.assign(tree.size(), 0);
  paths_.reserve(tree.size());
  subtree_end_.assign(tree.size(), 0);
  for (std::uint32_t i = 0; i < tree.size(); ++i) {
    if (i > 0) depth_[i] = depth_[static_cast<std::uint32_t>(tree.parent(i))] + 1;
    paths_.push_back(tree.path(i));
    if (tree.kind(i) == NodeKind::ForEach) foreach_nodes_.push_back(i);
  }
  // Pre-order: a node's subtree ends where the next node no deeper than it starts.
  std::vector<std::uint32_t> open;
  for (std::uint32_t i = 0; i <= tree.size(); ++i) {
    while (!open.empty() && (i == tree.size() || depth_[i] <= depth_[open.back()])) {
      subtree_end_[open.back()] = i;
      open.pop_back();
    }
    if (i < tree.size()) open.push_back(i);
  }
}

void TreeView::onTicked(std::uint32_t node, NodeStatus result) {
  if (node < shown_.size() && result != shown_[node]) changed(node, result);
  if (node != 0) return;
  // The root finishes last: the tick is over.
  if (!foreach_nodes_.empty()) pollInstances();
  if (in_place_ && dirty_ && std::chrono::steady_clock::now() - last_draw_ >= min_interval_) {
    draw();
  }
}

void TreeView::pollInstances() {
  for (Instance& inst : instances_) inst.live = false;
  for (const std::uint32_t f : foreach_nodes_) {
    for (const std::string& robot : tree_.instanceRobots(f)) {
      const Tree* live = tree_.instance(f, robot);
      if (!live) continue;
      auto it = std::find_if(instances_.begin(), instances_.end(), [&](const Instance& i) {
        return i.foreach_node == f && i.robot == robot;
      });
      if (it == instances_.end()) {
        Instance fresh{f, robot, {}};
        // Sorted by ForEach node, then robot: the order they are drawn in.
        it = instances_.insert(std::upper_bound(instances_.begin(), instances_.end(), fresh,
                                                [](const Instance& a, const Instance& b) {
                                                  return std::tie(a.foreach_node, a.robot) <
                                                         std::tie(b.foreach_node, b.robot);
                                                }),
                               std::move(fresh));
      }
      it->live = true;
      // An instance is its ForEach's template, node for node.
      const std::uint32_t size = std::min(live->size(), subtree_end_[f] - f - 1);
      it->shown.resize(size, NodeStatus::Idle);
      for (std::uint32_t k = 0; k < size; ++k) {
        if (live->status(k) != it->shown[k]) instanceChanged(*it, k, live->status(k));
      }
    }
  }
  // A robot that left had its instance halted: its running nodes are IDLE.
  for (Instance& inst : instances_) {
    if (inst.live) continue;
    for (std::uint32_t k = 0; k < inst.shown.size(); ++k) {
      if (inst.shown[k] != NodeStatus::Idle) instanceChanged(inst, k, NodeStatus::Idle);
    }
  }
  std::erase_if(instances_, [](const Instance& i) { return !i.live; });
}

std::string TreeView::instancePath(const Instance& inst, std::uint32_t node) const {
  // Instance node k is the template's node foreach_node + 1 + k (transition_log.h).
  const std::string& foreach_path = paths_[inst.foreach_node];
  const std::string& template_path = paths_[inst.foreach_node + 1 + node];
  return fmt::format("{}[{}]{}", foreach_path, inst.robot,
                     std::string_view(template_path).substr(foreach_path.size()));
}

void TreeView::instanceChanged(Instance& inst, std::uint32_t node, NodeStatus to) {
  if (!in_place_) {
    const double seconds = static_cast<double>(tree_.clock().now().count()) / 1e9;
    fmt::print(out_, "{:10.3f}  {}  {} -> {}\n", seconds, instancePath(inst, node),
               toString(inst.shown[node]), toString(to));
    std::fflush(out_);
  }
  inst.shown[node] = to;
  dirty_ = true;
}

void TreeView::onHalted(std::uint32_t node) {
  if (node < shown_.size() && shown_[node] != NodeStatus::Idle) changed(node, NodeStatus::Idle);
}

void TreeView::changed(std::uint32_t node, NodeStatus to) {
  if (!in_place_) {
    const double seconds = static_cast<double>(tree_.clock().now().count()) / 1e9;
    fmt::print(out_, "{:10.3f}  {}  {} -> {}\n", seconds, paths_[node], toString(shown_[node]),
               toString(to));
    std::fflush(out_);
  }
  shown_[node] = to;
  dirty_ = true;
}

void TreeView::flush() {
  if (in_place_ && dirty_) draw();
}

namespace {

const char* statusColor(NodeStatus s) {
  return s == NodeStatus::Running   ? "\x1b[33m"
         : s == NodeStatus::Success ? "\x1b[32m"
         : s == NodeStatus::Failure ? "\x1b[31m"
                                    : "\x1b[2m";
}

std::string_view lastSegment(std::string_view path) {
  const auto slash = path.rfind('/');
  return slash == std::string_view::npos ? path : path.substr(slash + 1);
}

void drawLine(std::string& frame, std::size_t depth, std::string_view name, NodeStatus s) {
  frame += fmt::format("{:{}}{}  {}{}\x1b[0m\n", "", 2 * depth, name, statusColor(s), toString(s));
}

}  // namespace

void TreeView::drawInstances(std::uint32_t f, std::string& frame, std::size_t& lines) const {
  for (const Instance& inst : instances_) {
    if (inst.foreach_node != f) continue;
    drawLine(frame, depth_[f] + 1, fmt::format("[{}]", inst.robot),
             inst.shown.empty() ? NodeStatus::Idle : inst.shown[0]);
    ++lines;
    for (std::uint32_t k = 0; k < inst.shown.size(); ++k) {
      const std::uint32_t t = f + 1 + k;  // the template's node
      // Folded under an idle parent, like the tree's own nodes.
      if (k > 0 &&
          inst.shown[static_cast<std::uint32_t>(tree_.parent(t)) - f - 1] == NodeStatus::Idle) {
        continue;
      }
      drawLine(frame, depth_[t] + 1, lastSegment(paths_[t]), inst.shown[k]);
      ++lines;
    }
  }
}

void TreeView::draw() {
  std::string frame;
  // Back to the first line of the previous frame, then clear to the end of the screen.
  if (drawn_lines_ > 0) frame += fmt::format("\x1b[{}F", drawn_lines_);
  frame += "\x1b[J";
  std::size_t lines = 0;
  for (std::uint32_t i = 0; i < shown_.size(); ++i) {
    // A node under an idle parent is folded away.
    if (i > 0 && shown_[static_cast<std::uint32_t>(tree_.parent(i))] == NodeStatus::Idle) continue;
    drawLine(frame, depth_[i], lastSegment(paths_[i]), shown_[i]);
    ++lines;
    if (tree_.kind(i) == NodeKind::ForEach) {
      // Its instances instead of its template, which never runs.
      drawInstances(i, frame, lines);
      i = subtree_end_[i] - 1;
    }
  }
  std::fputs(frame.c_str(), out_);
  std::fflush(out_);
  drawn_lines_ = lines;
  dirty_ = false;
  last_draw_ = std::chrono::steady_clock::now();
}

}  // namespace canopy::engine
