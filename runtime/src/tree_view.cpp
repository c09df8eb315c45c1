#include "canopy/runtime/tree_view.h"

#include <fmt/format.h>

namespace canopy::runtime {

TreeView::TreeView(Tree& tree, std::FILE* out, bool in_place,
                   std::chrono::milliseconds min_interval)
    : tree_(tree), out_(out), in_place_(in_place), min_interval_(min_interval) {
  shown_.assign(tree.size(), NodeStatus::Idle);
  depth_.assign(tree.size(), 0);
  paths_.reserve(tree.size());
  for (std::uint32_t i = 0; i < tree.size(); ++i) {
    if (i > 0) depth_[i] = depth_[static_cast<std::uint32_t>(tree.parent(i))] + 1;
    paths_.push_back(tree.path(i));
  }
}

void TreeView::onTicked(std::uint32_t node, NodeStatus result) {
  if (node < shown_.size() && result != shown_[node]) changed(node, result);
  // The root finishes last: the tick is over.
  if (node == 0 && in_place_ && dirty_ &&
      std::chrono::steady_clock::now() - last_draw_ >= min_interval_) {
    draw();
  }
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

void TreeView::draw() {
  std::string frame;
  // Back to the first line of the previous frame, then clear to the end of the screen.
  if (drawn_lines_ > 0) frame += fmt::format("\x1b[{}F", drawn_lines_);
  frame += "\x1b[J";
  std::size_t lines = 0;
  for (std::uint32_t i = 0; i < shown_.size(); ++i) {
    // A node under an idle parent is folded away.
    if (i > 0 && shown_[static_cast<std::uint32_t>(tree_.parent(i))] == NodeStatus::Idle) continue;
    const auto slash = paths_[i].rfind('/');
    const std::string_view name = slash == std::string::npos
                                      ? std::string_view(paths_[i])
                                      : std::string_view(paths_[i]).substr(slash + 1);
    const char* color = shown_[i] == NodeStatus::Running   ? "\x1b[33m"
                        : shown_[i] == NodeStatus::Success ? "\x1b[32m"
                        : shown_[i] == NodeStatus::Failure ? "\x1b[31m"
                                                           : "\x1b[2m";
    frame +=
        fmt::format("{:{}}{}  {}{}\x1b[0m\n", "", 2 * depth_[i], name, color, toString(shown_[i]));
    ++lines;
  }
  std::fputs(frame.c_str(), out_);
  std::fflush(out_);
  drawn_lines_ = lines;
  dirty_ = false;
  last_draw_ = std::chrono::steady_clock::now();
}

}  // namespace canopy::runtime
