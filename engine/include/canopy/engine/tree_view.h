#pragma once

/// A live console view of one host's tree, behind `canopy agent --view`. On a terminal it
/// redraws in place: one line per node with its status, indented by depth, the children of an
/// idle node folded away so the view stays compact; it redraws only after a tick that changed a
/// status, at most every `min_interval`. Elsewhere (a pipe, a file) it prints one plain line per
/// status change instead: "  1.250  root/seq/move  RUNNING -> SUCCESS".
///
/// A ForEach node shows its instances, one per live robot, in place of its template: their
/// nodes are named like the transition log names them ("main/each[t1]/go"). Instances are
/// read at the end of each tick, so the plain lines give each instance node's status after the
/// tick; a robot that leaves has its instance halted, shown as its running nodes going IDLE.
///
/// It is an ExecutionObserver (tree.h), so it costs a virtual call per node per tick: a tool
/// for watching an agent, not for production runs (use the transition log).

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "canopy/engine/tree.h"

namespace canopy::engine {

class TreeView final : public ExecutionObserver {
 public:
  TreeView(Tree& tree, std::FILE* out, bool in_place,
           std::chrono::milliseconds min_interval = std::chrono::milliseconds(100));

  void onTicked(std::uint32_t node, NodeStatus result) override;
  void onHalted(std::uint32_t node) override;
  /// Draws the pending changes now (in place mode), e.g. before the agent exits.
  void flush();

 private:
  /// One ForEach instance as last shown.
  struct Instance {
    std::uint32_t foreach_node;
    std::string robot;
    std::vector<NodeStatus> shown;  ///< By the instance's node ids.
    bool live = true;
  };

  void changed(std::uint32_t node, NodeStatus to);
  void pollInstances();
  void instanceChanged(Instance& inst, std::uint32_t node, NodeStatus to);
  std::string instancePath(const Instance& inst, std::uint32_t node) const;
  void drawInstances(std::uint32_t foreach_node, std::string& frame, std::size_t& lines) const;
  void draw();

  Tree& tree_;
  std::FILE* out_;
  bool in_place_;
  std::chrono::milliseconds min_interval_;
  std::vector<NodeStatus> shown_;
  std::vector<std::uint32_t> depth_;
  std::vector<std::string> paths_;
  std::vector<std::uint32_t> foreach_nodes_;
  std::vector<std::uint32_t> subtree_end_;  ///< One past each node's last descendant.
  std::vector<Instance> instances_;
  bool dirty_ = true;
  std::size_t drawn_lines_ = 0;
  std::chrono::steady_clock::time_point last_draw_{};
};

}  // namespace canopy::engine
