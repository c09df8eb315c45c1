#include "canopy/compiler/lower/expression_lowering.h"

#include <fmt/format.h>

#include <bit>

#include "canopy/compiler/sema/constant_folding.h"
#include "canopy/compiler/sema/sema.h"
#include "canopy/compiler/split/split_ir.h"

namespace canopy::lower {

using format::BaseType;
using format::Expression;
using format::Instr;
using format::Op;
using format::Value;

format::ValueType runtimeType(const Type& type, SourceRange at) {
  if (type.array_depth > 1) {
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

/// A runtime value as the constant folder's (they hold the same values).
Constant constantOf(const Value& v) {
  return std::visit(
      [](const auto& x) -> Constant {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, bool>) {
          return Constant::ofBool(x);
        } else if constexpr (std::is_same_v<T, std::int64_t>) {
          return Constant::ofInt(x);
        } else if constexpr (std::is_same_v<T, double>) {
          return Constant::ofFloat(x);
        } else if constexpr (std::is_same_v<T, std::string>) {
          return Constant::ofString(x);
        } else if constexpr (std::is_same_v<T, format::Duration>) {
          return Constant::ofDuration(x.count());
        } else if constexpr (std::is_same_v<T, format::Pose2D>) {
          return Constant::ofPose(x.x, x.y, x.yaw);
        } else if constexpr (std::is_same_v<T, std::monostate>) {
          return Constant{};
        } else {
          Constant out;
          out.kind = Constant::Kind::Array;
          for (const auto& item : x) out.items.push_back(constantOf(Value(item)));
          return out;
        }
      },
      v.storage());
}

/// The folder's constant as the runtime value of `type`; nothing for a value the runtime has
/// no form of (a robot).
std::optional<Value> valueOf(const Constant& c, const Type& type) {
  switch (c.kind) {
    case Constant::Kind::Bool:
      return Value(c.flag);
    case Constant::Kind::Int:
      return Value(c.integer);
    case Constant::Kind::Float:
      return Value(c.real);
    case Constant::Kind::String:
      return Value(c.text);
    case Constant::Kind::Duration:
      return Value(format::Duration{c.integer});
    case Constant::Kind::Pose:
      return Value(format::Pose2D{c.items[0].real, c.items[1].real, c.items[2].real});
    case Constant::Kind::Robot:
      return std::nullopt;
    case Constant::Kind::Array:
      break;
  }
  auto collect = [&]<class T>(std::vector<T> out) -> std::optional<Value> {
    for (const Constant& item : c.items) {
      std::optional<Value> v = valueOf(item, type.element());
      const T* element = v ? v->template get<T>() : nullptr;
      if (!element) return std::nullopt;
      out.push_back(*element);
    }
    return Value(std::move(out));
  };
  if (type.array_depth != 1) return std::nullopt;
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

std::optional<Value> ExpressionLowering::fold(const ast::Expr& e, std::uint32_t instance) {
  // A name is constant where the host binds it to a value (a `const`, a parameter given a
  // constant); bound to a slot, it is not.
  const NameConstants names = [&](const ast::NameExpr& n) -> std::optional<Constant> {
    NameBinding b = names_.resolve(n, instance);
    if (!b.constant) return std::nullopt;
    return constantOf(*b.constant);
  };
  std::optional<Constant> c = foldConstant(e, names);
  if (!c) return std::nullopt;
  return valueOf(*c, e.type);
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

std::int32_t ExpressionLowering::arraySlot(const ast::Expr& e, std::uint32_t instance) {
  if (e.kind != ast::ExprKind::Name) {
    unsupported(e.range, fmt::format("indexing `{}` (the runtime indexes array variables only)",
                                     split::exprText(e)));
  }
  return names_.slotOf(e.as<ast::NameExpr>(), instance);
}

void ExpressionLowering::emitAs(const ast::Expr& e, const Type& type, std::uint32_t instance,
                                Expression& out) {
  const Cell c = emit(e, instance, out);
  if (c == Cell::Int && type.kind == TypeKind::Float && !type.isArray()) push(out, Op::IntToFloat);
}

ExpressionLowering::Cell ExpressionLowering::emit(const ast::Expr& e, std::uint32_t instance,
                                                  Expression& out) {
  auto cell_of = [&](const Type& t) {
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
    return cell_of(e.type);
  }
  switch (e.kind) {
    case ast::ExprKind::Name: {
      if (e.type.isArray()) unsupported(e.range, "an array used as a value");
      const NameBinding b = names_.resolve(e.as<ast::NameExpr>(), instance);
      const Cell c = cell_of(e.type);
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
      const Cell c = cell_of(e.type);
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

ExpressionLowering::Cell ExpressionLowering::emitBinary(const ast::BinaryExpr& b,
                                                        std::uint32_t instance, Expression& out) {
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

ExpressionLowering::Cell ExpressionLowering::emitCall(const ast::CallExpr& c,
                                                      std::uint32_t instance, Expression& out) {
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
                                     const ast::Expr& value, std::uint32_t instance) {
  if (type.isArray()) return appendCopy(script, slot, value, instance);
  emitAs(value, type, instance, script);
  emitStore(slot, value.range, script, false);
}

void ExpressionLowering::appendCopy(Expression& script, std::int32_t slot, const ast::Expr& value,
                                    std::uint32_t instance) {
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

Expression ExpressionLowering::condition(const ast::Expr& e, std::uint32_t instance) {
  Expression out;
  emit(e, instance, out);
  out.source = split::exprText(e);
  return out;
}

Expression ExpressionLowering::assignment(const ast::Expr& target, const ast::Expr& value,
                                          std::uint32_t instance) {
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
