#pragma once

/// A live console view of one host's tree, behind `canopy agent --view`. On a terminal it
/// redraws in place: one line per node with its status, indented by depth, the children of an
/// idle node folded away so the view stays compact; it redraws only after a tick that changed a
/// status, at most every `min_interval`. Elsewhere (a pipe, a file) it prints one plain line per
/// status change instead: "  1.250  root/seq/move  RUNNING -> SUCCESS".
///
/// It is an ExecutionObserver (tree.h), so it costs a virtual call per node per tick: a tool
/// for watching an agent, not for production runs (use the transition log).

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "canopy/runtime/tree.h"

namespace canopy::runtime {

class TreeView final : public ExecutionObserver {
 public:
  TreeView(Tree& tree, std::FILE* out, bool in_place,
           std::chrono::milliseconds min_interval = std::chrono::milliseconds(100));

  void onTicked(std::uint32_t node, NodeStatus result) override;
  void onHalted(std::uint32_t node) override;
  /// Draws the pending changes now (in place mode), e.g. before the agent exits.
  void flush();

 private:
  void changed(std::uint32_t node, NodeStatus to);
  void draw();

  Tree& tree_;
  std::FILE* out_;
  bool in_place_;
  std::chrono::milliseconds min_interval_;
  std::vector<NodeStatus> shown_;
  std::vector<std::uint32_t> depth_;
  std::vector<std::string> paths_;
  bool dirty_ = true;
  std::size_t drawn_lines_ = 0;
  std::chrono::steady_clock::time_point last_draw_{};
};

}  // namespace canopy::runtime
