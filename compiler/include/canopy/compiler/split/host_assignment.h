#pragma once
/// HostAssignment: where every node of the instantiated tree runs. Read-only.
///
///   - A leaf runs where its action executes: on the robot named before the
///     dot (`r1.Spin()`, or `r.Spin()` with `r` bound to a robot by
///     instantiation); on the planner for an `on planner` action; otherwise
///     (core actions, checks, assignments, calls inside a robot tree) on the
///     host of the tree instance it belongs to.
///   - A control node whose children all live on one host lives there;
///     otherwise it lives on its own tree instance's host.
///   - `for each` stays on its instance's host (it tracks the robots joining
///     and leaving), whatever its body does.
///
/// Before: Instantiate ran (ids, instances, `robot` set).
/// After:  `host(n)` is defined for every instantiated node and recovery tree.

#include <vector>

#include "canopy/compiler/split/split_ir.h"

namespace canopy::split {

class HostAssignment {
 public:
  explicit HostAssignment(const SplitProgram& program);

  HostId host(const Node& n) const { return hosts_.at(n.id); }

 private:
  HostId assign(const Node& n);

  const SplitProgram& program_;
  std::vector<HostId> hosts_;
};

}  // namespace canopy::split
