#include "canopy/compiler/split/blackboard_access.h"

namespace canopy::split {

namespace {

using namespace canopy::ast;

void reads(const Expr& e, const Node& n, std::vector<Access>& out) {
  switch (e.kind) {
    case ExprKind::Name: {
      const Symbol* s = e.as<NameExpr>().symbol;
      if (!s) return;
      if (s->kind == SymbolKind::GlobalVar) out.push_back({{0, s}, false, &e, &n});
      bool local = s->kind == SymbolKind::LocalVar || s->kind == SymbolKind::Param;
      if (local && s->type.kind != TypeKind::Robot) {
        out.push_back({{n.instance, s}, false, &e, &n});
      }
      return;
    }
    case ExprKind::Member:
      reads(*e.as<MemberExpr>().base, n, out);
      return;
    case ExprKind::Index:
      reads(*e.as<IndexExpr>().base, n, out);
      reads(*e.as<IndexExpr>().index, n, out);
      return;
    case ExprKind::Call:
      for (const Arg& a : e.as<CallExpr>().args) reads(*a.value, n, out);
      return;
    case ExprKind::Unary:
      reads(*e.as<UnaryExpr>().operand, n, out);
      return;
    case ExprKind::Binary:
      reads(*e.as<BinaryExpr>().lhs, n, out);
      reads(*e.as<BinaryExpr>().rhs, n, out);
      return;
    case ExprKind::Array:
      for (const ExprPtr& el : e.as<ArrayLit>().elements) reads(*el, n, out);
      return;
    default:
      return;
  }
}

/// `x = ...`, `x[i] = ...`, `path -> x`: writes the variable at the base,
/// reads any index.
void writes(const Expr& e, const Node& n, std::vector<Access>& out) {
  if (e.kind == ExprKind::Index) {
    writes(*e.as<IndexExpr>().base, n, out);
    reads(*e.as<IndexExpr>().index, n, out);
    return;
  }
  if (e.kind == ExprKind::Member) {
    writes(*e.as<MemberExpr>().base, n, out);
    return;
  }
  std::size_t before = out.size();
  reads(e, n, out);
  for (std::size_t i = before; i < out.size(); ++i) out[i].write = true;
}

void collect(const Node& n, std::vector<Access>& out, bool recurse) {
  for (const PortBinding& a : n.args) {
    if (!a.value) continue;
    if (a.output)
      writes(*a.value, n, out);
    else
      reads(*a.value, n, out);
  }
  if (n.assign_target) writes(*n.assign_target, n, out);
  if (n.expr) reads(*n.expr, n, out);
  if (!recurse) return;
  for (const NodePtr& c : n.children) collect(*c, out, true);
}

}  // namespace

std::vector<Access> blackboardAccesses(const Node& n) {
  std::vector<Access> out;
  collect(n, out, true);
  return out;
}

std::vector<Access> ownAccesses(const Node& n) {
  std::vector<Access> out;
  collect(n, out, false);
  return out;
}

std::string splitLabel(const Node& n) {
  switch (n.kind) {
    case IrNodeKind::Subtree:
    case IrNodeKind::Action:
    case IrNodeKind::Condition:
      return n.name;
    case IrNodeKind::Composite:
      return paperName(n.composite);
    case IrNodeKind::Decorator:
      return paperName(n.decorator);
    default:
      return irNodeKindName(n.kind);
  }
}

}  // namespace canopy::split
