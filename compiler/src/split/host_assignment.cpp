#include "canopy/compiler/split/host_assignment.h"

namespace canopy::split {

HostAssignment::HostAssignment(const SplitProgram& program)
    : program_(program), hosts_(program.node_count, kNoHost) {
  if (program.instantiated) assign(*program.instantiated);
  for (const NodePtr& r : program.recoveries) {
    if (r) assign(*r);
  }
}

HostId HostAssignment::assign(const Node& n) {
  HostId own = program_.instances.at(n.instance).host;
  HostId result = own;
  switch (n.kind) {
    case IrNodeKind::Action:
    case IrNodeKind::Condition: {
      bool on_planner =
          n.target && n.target->decl &&
          n.target->decl->as<ast::ActionDecl>().placement.kind == ast::PlacementKind::Planner;
      if (n.robot != kNoHost)
        result = n.robot;
      else if (on_planner)
        result = kPlannerHost;
      break;
    }
    case IrNodeKind::ForEach:
      for (const NodePtr& c : n.children) assign(*c);
      break;
    default: {
      HostId common = kNoHost;
      bool mixed = false;
      for (const NodePtr& c : n.children) {
        HostId h = assign(*c);
        if (common == kNoHost)
          common = h;
        else if (common != h)
          mixed = true;
      }
      if (!mixed && common != kNoHost) result = common;
      break;
    }
  }
  hosts_.at(n.id) = result;
  return result;
}

}  // namespace canopy::split
