#include "canopy/compiler/lower/expression_lowering.h"

#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <limits>

#include "canopy/compiler/sema/sema.h"
#include "canopy/compiler/split/split_ir.h"

namespace canopy::lower {

using format::BaseType;
using format::Expression;
using format::Instr;
using format::Op;
using format::Value;

format::ValueType runtimeType(const Type& type, SourceRange at) {
  if (type.arrayDepth > 1) {
    throw LoweringError(at, fmt::format("unsupported in this version: `{}` (the runtime has "
                                        "no arrays of arrays)",
                                        type.str()));
  }
  BaseType base = BaseType::Bool;
  switch (type.kind) {
    case TypeKind::Bool:
      base = BaseType::Bool;
      break;
    case TypeKind::Int:
      base = BaseType::Int;
      break;
    case TypeKind::Float:
      base = BaseType::Float;
      break;
    case TypeKind::String:
      base = BaseType::String;
      break;
    case TypeKind::Duration:
      base = BaseType::Duration;
      break;
    case TypeKind::Pose2D:
      base = BaseType::Pose2D;
      break;
    case TypeKind::Opaque:
      base = BaseType::Opaque;
      break;
    default:
      throw LoweringError(at,
                          fmt::format("internal error: `{}` is not a blackboard type", type.str()));
  }
  return {base, type.isArray()};
}

Value convertValue(Value v, const Type& type) {
  if (type.kind != TypeKind::Float) return v;
  if (const auto* i = v.get<std::int64_t>()) return Value(static_cast<double>(*i));
  if (const auto* a = v.get<std::vector<std::int64_t>>()) {
    std::vector<double> out(a->begin(), a->end());
    return Value(std::move(out));
  }
  return v;
}

namespace {

std::optional<double> number(const Value& v) {
  if (const auto* i = v.get<std::int64_t>()) return static_cast<double>(*i);
  if (const auto* f = v.get<double>()) return *f;
  return std::nullopt;
}

/// Integer arithmetic as the runtime does it; nullopt where the runtime would fail, so the
/// failure happens (and is reported) when the node runs.
std::optional<std::int64_t> intOp(ast::BinaryOp op, std::int64_t a, std::int64_t b) {
  std::int64_t r = 0;
  switch (op) {
    case ast::BinaryOp::Add:
      if (__builtin_add_overflow(a, b, &r)) return std::nullopt;
      return r;
    case ast::BinaryOp::Sub:
      if (__builtin_sub_overflow(a, b, &r)) return std::nullopt;
      return r;
    case ast::BinaryOp::Mul:
      if (__builtin_mul_overflow(a, b, &r)) return std::nullopt;
      return r;
    case ast::BinaryOp::Div:
    case ast::BinaryOp::Mod:
      if (b == 0 || (a == std::numeric_limits<std::int64_t>::min() && b == -1)) return std::nullopt;
      return op == ast::BinaryOp::Div ? a / b : a % b;
    default:
      return std::nullopt;
  }
}

std::optional<Value> compare(ast::BinaryOp op, double a, double b) {
  switch (op) {
    case ast::BinaryOp::Lt:
      return Value(a < b);
    case ast::BinaryOp::Le:
      return Value(a <= b);
    case ast::BinaryOp::Gt:
      return Value(a > b);
    case ast::BinaryOp::Ge:
      return Value(a >= b);
    case ast::BinaryOp::Eq:
      return Value(a == b);
    case ast::BinaryOp::Ne:
      return Value(a != b);
    default:
      return std::nullopt;
  }
}

std::optional<Value> foldBinary(ast::BinaryOp op, const Value& l, const Value& r) {
  using B = ast::BinaryOp;
  const auto* li = l.get<std::int64_t>();
  const auto* ri = r.get<std::int64_t>();
  if (const auto* lb = l.get<bool>(); lb && r.get<bool>()) {
    const bool rb = *r.get<bool>();
    if (op == B::And) return Value(*lb && rb);
    if (op == B::Or) return Value(*lb || rb);
    if (op == B::Eq) return Value(*lb == rb);
    if (op == B::Ne) return Value(*lb != rb);
    return std::nullopt;
  }
  if (const auto* ls = l.get<std::string>(); ls && r.get<std::string>()) {
    if (op == B::Eq) return Value(*ls == *r.get<std::string>());
    if (op == B::Ne) return Value(*ls != *r.get<std::string>());
    return std::nullopt;
  }
  const auto* ld = l.get<format::Duration>();
  const auto* rd = r.get<format::Duration>();
  if (ld && rd) {
    if (op == B::Add || op == B::Sub) {
      if (auto v = intOp(op, ld->count(), rd->count())) return Value(format::Duration{*v});
      return std::nullopt;
    }
    return compare(op, static_cast<double>(ld->count()), static_cast<double>(rd->count()));
  }
  if (li && ri) {
    if (auto c = compare(op, static_cast<double>(*li), static_cast<double>(*ri))) {
      return Value(op == B::Lt   ? *li < *ri
                   : op == B::Le ? *li <= *ri
                   : op == B::Gt ? *li > *ri
                   : op == B::Ge ? *li >= *ri
                   : op == B::Eq ? *li == *ri
                                 : *li != *ri);
    }
    if (auto v = intOp(op, *li, *ri)) return Value(*v);
    return std::nullopt;
  }
  const std::optional<double> a = number(l), b = number(r);
  if (!a || !b) return std::nullopt;
  if (auto c = compare(op, *a, *b)) return c;
  switch (op) {
    case B::Add:
      return Value(*a + *b);
    case B::Sub:
      return Value(*a - *b);
    case B::Mul:
      return Value(*a * *b);
    case B::Div:
      return *b == 0 ? std::nullopt : std::optional<Value>(Value(*a / *b));
    case B::Mod:
      return *b == 0 ? std::nullopt : std::optional<Value>(Value(std::fmod(*a, *b)));
    default:
      return std::nullopt;
  }
}

template <class T>
std::optional<Value> element(const Value& array, std::int64_t i) {
  const auto* a = array.get<std::vector<T>>();
  if (!a || i < 0 || static_cast<std::size_t>(i) >= a->size()) return std::nullopt;
  return Value(T((*a)[static_cast<std::size_t>(i)]));
}

std::optional<std::int64_t> arrayLength(const Value& v) {
  return std::visit(
      [](const auto& x) -> std::optional<std::int64_t> {
        using T = std::decay_t<decltype(x)>;
        if constexpr (requires { x.size(); } && !std::is_same_v<T, std::string>) {
          return static_cast<std::int64_t>(x.size());
        } else {
          return std::nullopt;
        }
      },
      v.storage());
}

std::optional<Value> arrayOf(const std::vector<Value>& elements, const Type& type) {
  auto collect = [&]<class T>(std::vector<T> out) -> std::optional<Value> {
    for (const Value& e : elements) {
      const T* v = convertValue(e, type.element()).template get<T>();
      if (!v) return std::nullopt;
      out.push_back(*v);
    }
    return Value(std::move(out));
  };
  switch (type.kind) {
    case TypeKind::Bool:
      return collect(std::vector<bool>{});
    case TypeKind::Int:
      return collect(std::vector<std::int64_t>{});
    case TypeKind::Float:
      return collect(std::vector<double>{});
    case TypeKind::String:
      return collect(std::vector<std::string>{});
    case TypeKind::Duration:
      return collect(std::vector<format::Duration>{});
    case TypeKind::Pose2D:
      return collect(std::vector<format::Pose2D>{});
    default:
      return std::nullopt;
  }
}

}  // namespace

std::optional<Value> ExpressionLowering::fold(const ast::Expr& e, uint32_t instance) {
  switch (e.kind) {
    case ast::ExprKind::Int:
      return Value(e.as<ast::IntLit>().value);
    case ast::ExprKind::Float:
      return Value(e.as<ast::FloatLit>().value);
    case ast::ExprKind::Duration:
      return Value(format::Duration{e.as<ast::DurationLit>().nanoseconds});
    case ast::ExprKind::String:
      return Value(e.as<ast::StringLit>().value);
    case ast::ExprKind::Bool:
      return Value(e.as<ast::BoolLit>().value);
    case ast::ExprKind::Name:
      return names_.resolve(e.as<ast::NameExpr>(), instance).constant;
    case ast::ExprKind::Unary: {
      const auto& u = e.as<ast::UnaryExpr>();
      std::optional<Value> v = fold(*u.operand, instance);
      if (!v) return std::nullopt;
      if (u.op == ast::UnaryOp::Not) {
        if (const bool* b = v->get<bool>()) return Value(!*b);
        return std::nullopt;
      }
      if (const auto* i = v->get<std::int64_t>()) {
        if (*i == std::numeric_limits<std::int64_t>::min()) return std::nullopt;
        return Value(-*i);
      }
      if (const auto* f = v->get<double>()) return Value(-*f);
      if (const auto* d = v->get<format::Duration>()) return Value(-*d);
      return std::nullopt;
    }
    case ast::ExprKind::Binary: {
      const auto& b = e.as<ast::BinaryExpr>();
      std::optional<Value> l = fold(*b.lhs, instance);
      if (!l) return std::nullopt;
      std::optional<Value> r = fold(*b.rhs, instance);
      if (!r) return std::nullopt;
      return foldBinary(b.op, *l, *r);
    }
    case ast::ExprKind::Member: {
      const auto& m = e.as<ast::MemberExpr>();
      std::optional<Value> base = fold(*m.base, instance);
      const format::Pose2D* p = base ? base->get<format::Pose2D>() : nullptr;
      if (!p) return std::nullopt;
      if (m.member.name == "x") return Value(p->x);
      if (m.member.name == "y") return Value(p->y);
      if (m.member.name == "yaw") return Value(p->yaw);
      return std::nullopt;
    }
    case ast::ExprKind::Index: {
      const auto& x = e.as<ast::IndexExpr>();
      std::optional<Value> base = fold(*x.base, instance);
      std::optional<Value> index = base ? fold(*x.index, instance) : std::nullopt;
      const auto* i = index ? index->get<std::int64_t>() : nullptr;
      if (!i) return std::nullopt;
      for (auto v : {element<bool>(*base, *i), element<std::int64_t>(*base, *i),
                     element<double>(*base, *i), element<std::string>(*base, *i),
                     element<format::Duration>(*base, *i), element<format::Pose2D>(*base, *i)}) {
        if (v) return v;
      }
      return std::nullopt;
    }
    case ast::ExprKind::Array: {
      std::vector<Value> elements;
      for (const ast::ExprPtr& el : e.as<ast::ArrayLit>().elements) {
        std::optional<Value> v = fold(*el, instance);
        if (!v) return std::nullopt;
        elements.push_back(std::move(*v));
      }
      return arrayOf(elements, e.type);
    }
    case ast::ExprKind::Call: {
      const auto& c = e.as<ast::CallExpr>();
      std::vector<Value> args;
      for (const ast::Arg& a : c.args) {
        std::optional<Value> v = fold(*a.value, instance);
        if (!v) return std::nullopt;
        args.push_back(std::move(*v));
      }
      const std::string name = c.target ? c.target->name : "";
      if (name == "Pose2D" && args.size() == 3) {
        std::optional<double> x = number(args[0]), y = number(args[1]), yaw = number(args[2]);
        if (!x || !y || !yaw) return std::nullopt;
        return Value(format::Pose2D{*x, *y, *yaw});
      }
      if (name == "len" && args.size() == 1) {
        if (const auto* s = args[0].get<std::string>()) {
          return Value(static_cast<std::int64_t>(s->size()));
        }
        if (auto n = arrayLength(args[0])) return Value(*n);
      }
      return std::nullopt;
    }
    default:
      return std::nullopt;
  }
}

// ------------------------------------------------------------------ code

namespace {

void push(Expression& out, Op op, std::int32_t arg = 0, std::int64_t imm = 0) {
  Instr i{op};
  i.arg = arg;
  i.imm = imm;
  out.code.push_back(i);
}

[[noreturn]] void unsupported(SourceRange at, const std::string& what) {
  throw LoweringError(at, "unsupported in this version: " + what);
}

/// The variant of slot op `family` (e.g. Op::LoadBool) for `slot`'s type.
Op slotOp(const format::BlackboardSpec& blackboard, Op family, std::int32_t slot, SourceRange at) {
  const format::SlotSpec& s = blackboard.slots.at(static_cast<std::size_t>(slot));
  const std::optional<Op> op = format::slotTyped(family, s.type.base);
  if (!op) unsupported(at, fmt::format("an opaque value (`{}`) in an expression", s.name));
  return *op;
}

/// Whether every op of `ops` takes two values of type `t`.
template <std::size_t N>
constexpr bool binaryOpsTake(const Op (&ops)[N], format::StackType t) {
  for (const Op op : ops) {
    const auto& pops = format::instructionInfo(op).pops;
    if (pops[0] != t || pops[1] != t || pops[2] != format::StackType::None) return false;
  }
  return true;
}

}  // namespace

void ExpressionLowering::emitConstant(const Value& v, SourceRange at, Expression& out) {
  if (const bool* b = v.get<bool>()) return push(out, Op::PushBool, 0, *b ? 1 : 0);
  if (const auto* i = v.get<std::int64_t>()) return push(out, Op::PushInt, 0, *i);
  if (const auto* d = v.get<format::Duration>()) return push(out, Op::PushInt, 0, d->count());
  if (const auto* f = v.get<double>()) {
    return push(out, Op::PushFloat, 0, std::bit_cast<std::int64_t>(*f));
  }
  if (const auto* s = v.get<std::string>()) {
    out.strings.push_back(*s);
    return push(out, Op::PushString, static_cast<std::int32_t>(out.strings.size() - 1));
  }
  if (const auto* p = v.get<format::Pose2D>()) {
    for (double c : {p->x, p->y, p->yaw})
      push(out, Op::PushFloat, 0, std::bit_cast<std::int64_t>(c));
    return push(out, Op::MakePose);
  }
  unsupported(at, "an array value inside an expression (only array variables can be indexed)");
}

std::int32_t ExpressionLowering::arraySlot(const ast::Expr& e, uint32_t instance) {
  if (e.kind != ast::ExprKind::Name) {
    unsupported(e.range, fmt::format("indexing `{}` (the runtime indexes array variables only)",
                                     split::exprText(e)));
  }
  return names_.slotOf(e.as<ast::NameExpr>(), instance);
}

void ExpressionLowering::emitAs(const ast::Expr& e, const Type& type, uint32_t instance,
                                Expression& out) {
  const Cell c = emit(e, instance, out);
  if (c == Cell::Int && type.kind == TypeKind::Float && !type.isArray()) push(out, Op::IntToFloat);
}

ExpressionLowering::Cell ExpressionLowering::emit(const ast::Expr& e, uint32_t instance,
                                                  Expression& out) {
  auto cellOf = [&](const Type& t) {
    switch (t.kind) {
      case TypeKind::Bool:
        return Cell::Bool;
      case TypeKind::Int:
      case TypeKind::Duration:
        return Cell::Int;
      case TypeKind::Float:
        return Cell::Float;
      case TypeKind::String:
        return Cell::String;
      case TypeKind::Pose2D:
        return Cell::Pose;
      default:
        unsupported(e.range, fmt::format("a `{}` value in an expression", t.str()));
    }
  };
  if (std::optional<Value> v = fold(e, instance); v && !e.type.isArray()) {
    emitConstant(*v, e.range, out);
    return cellOf(e.type);
  }
  switch (e.kind) {
    case ast::ExprKind::Name: {
      if (e.type.isArray()) unsupported(e.range, "an array used as a value");
      const NameBinding b = names_.resolve(e.as<ast::NameExpr>(), instance);
      const Cell c = cellOf(e.type);
      push(out, slotOp(blackboard_, Op::LoadBool, b.slot, e.range), b.slot);
      return c;
    }
    case ast::ExprKind::Member: {
      const auto& m = e.as<ast::MemberExpr>();
      if (emit(*m.base, instance, out) != Cell::Pose) unsupported(e.range, "this member access");
      push(out, Op::Field, m.member.name == "x" ? 0 : m.member.name == "y" ? 1 : 2);
      return Cell::Float;
    }
    case ast::ExprKind::Index: {
      const auto& x = e.as<ast::IndexExpr>();
      const std::int32_t slot = arraySlot(*x.base, instance);
      emit(*x.index, instance, out);
      const Cell c = cellOf(e.type);
      push(out, slotOp(blackboard_, Op::IndexBool, slot, e.range), slot);
      return c;
    }
    case ast::ExprKind::Unary: {
      const auto& u = e.as<ast::UnaryExpr>();
      const Cell c = emit(*u.operand, instance, out);
      if (u.op == ast::UnaryOp::Not) {
        push(out, Op::Not);
        return Cell::Bool;
      }
      push(out, c == Cell::Float ? Op::NegF : Op::NegI);
      return c;
    }
    case ast::ExprKind::Binary:
      return emitBinary(e.as<ast::BinaryExpr>(), instance, out);
    case ast::ExprKind::Call:
      return emitCall(e.as<ast::CallExpr>(), instance, out);
    default:
      unsupported(e.range, fmt::format("the expression `{}`", split::exprText(e)));
  }
}

ExpressionLowering::Cell ExpressionLowering::emitBinary(const ast::BinaryExpr& b, uint32_t instance,
                                                        Expression& out) {
  using B = ast::BinaryOp;
  if (b.op == B::And || b.op == B::Or) {
    emit(*b.lhs, instance, out);
    const std::size_t jump = out.code.size();
    push(out, b.op == B::And ? Op::AndJump : Op::OrJump);
    emit(*b.rhs, instance, out);
    out.code[jump].arg = static_cast<std::int32_t>(out.code.size() - jump);
    return Cell::Bool;
  }
  const bool floats = b.lhs->type.kind == TypeKind::Float || b.rhs->type.kind == TypeKind::Float;
  const Type operand = Type::of(floats ? TypeKind::Float : TypeKind::Int);
  const TypeKind lk = b.lhs->type.kind;
  if (lk == TypeKind::Bool || lk == TypeKind::String) {
    emit(*b.lhs, instance, out);
    emit(*b.rhs, instance, out);
    const bool s = lk == TypeKind::String;
    if (b.op == B::Eq)
      push(out, s ? Op::EqS : Op::EqB);
    else if (b.op == B::Ne)
      push(out, s ? Op::NeS : Op::NeB);
    else
      unsupported(b.range, fmt::format("`{}` on {} values", spelling(b.op), b.lhs->type.str()));
    return Cell::Bool;
  }
  if (lk == TypeKind::Pose2D) unsupported(b.range, "comparing or combining Pose2D values");
  emitAs(*b.lhs, operand, instance, out);
  emitAs(*b.rhs, operand, instance, out);
  // In ast::BinaryOp's order; arithmetic first, then comparisons (checked below).
  static constexpr Op kInt[] = {Op::MulI, Op::DivI, Op::ModI, Op::AddI, Op::SubI, Op::LtI,
                                Op::LeI,  Op::GtI,  Op::GeI,  Op::EqI,  Op::NeI};
  static constexpr Op kFloat[] = {Op::MulF, Op::DivF, Op::ModF, Op::AddF, Op::SubF, Op::LtF,
                                  Op::LeF,  Op::GtF,  Op::GeF,  Op::EqF,  Op::NeF};
  static_assert(binaryOpsTake(kInt, format::StackType::Int));
  static_assert(binaryOpsTake(kFloat, format::StackType::Float));
  const int index = static_cast<int>(b.op);
  push(out, floats ? kFloat[index] : kInt[index]);
  if (index >= static_cast<int>(B::Lt)) return Cell::Bool;
  return floats ? Cell::Float : Cell::Int;
}

ExpressionLowering::Cell ExpressionLowering::emitCall(const ast::CallExpr& c, uint32_t instance,
                                                      Expression& out) {
  const std::string name = c.target ? c.target->name : "";
  if (name == "Pose2D" && c.args.size() == 3) {
    for (const ast::Arg& a : c.args) emitAs(*a.value, Type::of(TypeKind::Float), instance, out);
    push(out, Op::MakePose);
    return Cell::Pose;
  }
  if (name == "len" && c.args.size() == 1) {
    if (c.args[0].value->type.kind == TypeKind::String && !c.args[0].value->type.isArray()) {
      emit(*c.args[0].value, instance, out);
      push(out, Op::LenString);
    } else {
      push(out, Op::LenArray, arraySlot(*c.args[0].value, instance));
    }
    return Cell::Int;
  }
  const bool floats = c.type.kind == TypeKind::Float;
  const Type operand = Type::of(floats ? TypeKind::Float : TypeKind::Int);
  if (name == "abs" && c.args.size() == 1) {
    emitAs(*c.args[0].value, operand, instance, out);
    push(out, floats ? Op::AbsF : Op::AbsI);
    return floats ? Cell::Float : Cell::Int;
  }
  if ((name == "min" || name == "max") && c.args.size() == 2) {
    emitAs(*c.args[0].value, operand, instance, out);
    emitAs(*c.args[1].value, operand, instance, out);
    push(out, name == "min" ? (floats ? Op::MinF : Op::MinI) : (floats ? Op::MaxF : Op::MaxI));
    return floats ? Cell::Float : Cell::Int;
  }
  unsupported(c.range, fmt::format("the call `{}` inside an expression", split::exprText(c)));
}

void ExpressionLowering::emitStore(std::int32_t slot, SourceRange at, Expression& out,
                                   bool indexed) {
  const format::ValueType t = blackboard_.slots.at(static_cast<std::size_t>(slot)).type;
  if (t.base == BaseType::Opaque) unsupported(at, "assigning an opaque value");
  if (t.is_array && !indexed) unsupported(at, "assigning a whole array");
  push(out, slotOp(blackboard_, indexed ? Op::StoreIndexBool : Op::StoreBool, slot, at), slot);
}

void ExpressionLowering::appendStore(Expression& script, std::int32_t slot, const Type& type,
                                     const ast::Expr& value, uint32_t instance) {
  if (type.isArray()) return appendCopy(script, slot, value, instance);
  emitAs(value, type, instance, script);
  emitStore(slot, value.range, script, false);
}

void ExpressionLowering::appendCopy(Expression& script, std::int32_t slot, const ast::Expr& value,
                                    uint32_t instance) {
  if (value.kind != ast::ExprKind::Name) {
    unsupported(value.range,
                fmt::format("the array value `{}` (copy an array variable or constant)",
                            split::exprText(value)));
  }
  const std::int32_t from = names_.slotOf(value.as<ast::NameExpr>(), instance);
  const format::ValueType to = blackboard_.slots.at(static_cast<std::size_t>(slot)).type;
  if (blackboard_.slots.at(static_cast<std::size_t>(from)).type != to) {
    unsupported(value.range, fmt::format("copying `{}` into an array of another element type",
                                         split::exprText(value)));
  }
  appendSlotCopy(script, slot, from);
}

void ExpressionLowering::appendSlotCopy(Expression& script, std::int32_t to, std::int32_t from) {
  push(script, Op::CopyArray, to, from);
}

Expression ExpressionLowering::condition(const ast::Expr& e, uint32_t instance) {
  Expression out;
  emit(e, instance, out);
  out.source = split::exprText(e);
  return out;
}

Expression ExpressionLowering::assignment(const ast::Expr& target, const ast::Expr& value,
                                          uint32_t instance) {
  Expression out;
  if (target.kind == ast::ExprKind::Name) {
    const NameBinding b = names_.resolve(target.as<ast::NameExpr>(), instance);
    if (b.slot < 0) unsupported(target.range, "assigning to a constant");
    appendStore(out, b.slot, target.type, value, instance);
  } else if (target.kind == ast::ExprKind::Index) {
    const auto& x = target.as<ast::IndexExpr>();
    const std::int32_t slot = arraySlot(*x.base, instance);
    emit(*x.index, instance, out);
    emitAs(value, target.type, instance, out);
    emitStore(slot, target.range, out, true);
  } else {
    unsupported(target.range, fmt::format("assigning to `{}`", split::exprText(target)));
  }
  out.source = split::exprText(target) + " = " + split::exprText(value);
  return out;
}

}  // namespace canopy::lower
