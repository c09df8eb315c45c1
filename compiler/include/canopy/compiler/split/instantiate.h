#pragma once
/// Instantiate: from the checked AST to one split-IR tree rooted at `main`.
///
/// Rewrites: every tree call into a Subtree node whose body is a fresh copy
/// of the tree (an Instance), so robot parameters, which are compile-time, are
/// bound per call site: `Patrol(r = r1)` and `Patrol(r = r2)` are two
/// instances, and `r.Navigate(...)` inside each names its own robot. Planner
/// and robot trees are both inlined this way (never shared), which keeps
/// every node's robot and blackboard scope explicit; the Subtree node keeps the
/// tree's name and arguments so the printers and the bundle can show the call.
/// Also instantiates each robot type's `recovery` tree once per robot host.
///
/// Before: sema ran without errors (every call has its target; recursion was
///         rejected with E0113, so instantiation terminates).
/// After:  `SplitProgram::instantiated`, `hosts`, `instances`, `recoveries`
///         are filled; every node has a preorder `id`, its `instance`, and a
///         leaf naming a robot has `robot` set. No node has a host yet.

#include "canopy/compiler/sema/sema.h"
#include "canopy/compiler/split/split_ir.h"

namespace canopy::split {

class Instantiate {
 public:
  explicit Instantiate(const Program& program) : program_(program) {}
  void run(SplitProgram& out);

 private:
  const Program& program_;
};

}  // namespace canopy::split
