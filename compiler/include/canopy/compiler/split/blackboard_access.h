#pragma once
/// Which blackboard variables a subtree reads and writes. Shared by the
/// checks (parallel races) and the split (what travels in a command and what
/// comes back in the state).

#include <vector>

#include "canopy/compiler/split/split_ir.h"

namespace canopy::split {

/// A variable of one tree instance (instance 0: a planner global).
struct VarRef {
  std::uint32_t instance = 0;
  const Symbol* symbol = nullptr;
  friend auto operator<=>(const VarRef&, const VarRef&) = default;
};

struct Access {
  VarRef var;
  bool write = false;
  const ast::Expr* at = nullptr;  ///< the name as written
  const Node* node = nullptr;     ///< the node whose expression it is
};

/// Every read and write of a blackboard variable in `n`'s subtree, in
/// preorder. Constants and robots are compile-time and not listed.
std::vector<Access> blackboardAccesses(const Node& n);
/// The same for `n`'s own expressions only (not its children).
std::vector<Access> ownAccesses(const Node& n);

/// What a split at `n` is named after: the tree or action called, or the
/// control node's paper name (`Sequence`).
std::string splitLabel(const Node& n);

}  // namespace canopy::split
