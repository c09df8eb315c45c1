#include "canopy/format/expression.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <bit>
#include <optional>
#include <stdexcept>

#include "canopy/format/detail/expression_detail.h"
#include "canopy/format/tree_spec.h"
#include "text_util.h"

namespace canopy::format {

namespace {

/// What an instruction's operand is, in the assembly text.
enum class Operand : std::uint8_t { None, Bool, Int, Float, String, Slot, SlotPair, Field, Jump };

struct OpInfo {
  Op op;
  std::string_view mnemonic;
  Operand operand;
};

constexpr std::array<OpInfo, 71> kOps = {{
    {Op::PushBool, "push.b", Operand::Bool},
    {Op::PushInt, "push.i", Operand::Int},
    {Op::PushFloat, "push.f", Operand::Float},
    {Op::PushString, "push.s", Operand::String},
    {Op::LoadBool, "load", Operand::Slot},
    {Op::LoadInt, "load", Operand::Slot},
    {Op::LoadFloat, "load", Operand::Slot},
    {Op::LoadPose, "load", Operand::Slot},
    {Op::LoadString, "load", Operand::Slot},
    {Op::StoreBool, "store", Operand::Slot},
    {Op::StoreInt, "store", Operand::Slot},
    {Op::StoreFloat, "store", Operand::Slot},
    {Op::StorePose, "store", Operand::Slot},
    {Op::StoreString, "store", Operand::Slot},
    {Op::IndexBool, "index", Operand::Slot},
    {Op::IndexInt, "index", Operand::Slot},
    {Op::IndexFloat, "index", Operand::Slot},
    {Op::IndexPose, "index", Operand::Slot},
    {Op::IndexString, "index", Operand::Slot},
    {Op::StoreIndexBool, "store.index", Operand::Slot},
    {Op::StoreIndexInt, "store.index", Operand::Slot},
    {Op::StoreIndexFloat, "store.index", Operand::Slot},
    {Op::StoreIndexPose, "store.index", Operand::Slot},
    {Op::StoreIndexString, "store.index", Operand::Slot},
    {Op::LenArray, "len", Operand::Slot},
    {Op::LenString, "len.s", Operand::None},
    {Op::Field, "field", Operand::Field},
    {Op::MakePose, "pose", Operand::None},
    {Op::IntToFloat, "itof", Operand::None},
    {Op::FloatToInt, "ftoi", Operand::None},
    {Op::AddI, "add.i", Operand::None},
    {Op::SubI, "sub.i", Operand::None},
    {Op::MulI, "mul.i", Operand::None},
    {Op::DivI, "div.i", Operand::None},
    {Op::ModI, "mod.i", Operand::None},
    {Op::NegI, "neg.i", Operand::None},
    {Op::AbsI, "abs.i", Operand::None},
    {Op::MinI, "min.i", Operand::None},
    {Op::MaxI, "max.i", Operand::None},
    {Op::AddF, "add.f", Operand::None},
    {Op::SubF, "sub.f", Operand::None},
    {Op::MulF, "mul.f", Operand::None},
    {Op::DivF, "div.f", Operand::None},
    {Op::ModF, "mod.f", Operand::None},
    {Op::NegF, "neg.f", Operand::None},
    {Op::AbsF, "abs.f", Operand::None},
    {Op::MinF, "min.f", Operand::None},
    {Op::MaxF, "max.f", Operand::None},
    {Op::EqI, "eq.i", Operand::None},
    {Op::NeI, "ne.i", Operand::None},
    {Op::LtI, "lt.i", Operand::None},
    {Op::LeI, "le.i", Operand::None},
    {Op::GtI, "gt.i", Operand::None},
    {Op::GeI, "ge.i", Operand::None},
    {Op::EqF, "eq.f", Operand::None},
    {Op::NeF, "ne.f", Operand::None},
    {Op::LtF, "lt.f", Operand::None},
    {Op::LeF, "le.f", Operand::None},
    {Op::GtF, "gt.f", Operand::None},
    {Op::GeF, "ge.f", Operand::None},
    {Op::EqB, "eq.b", Operand::None},
    {Op::NeB, "ne.b", Operand::None},
    {Op::EqS, "eq.s", Operand::None},
    {Op::NeS, "ne.s", Operand::None},
    {Op::Not, "not", Operand::None},
    {Op::Jump, "jump", Operand::Jump},
    {Op::JumpIfFalse, "jfalse", Operand::Jump},
    {Op::AndJump, "and.jump", Operand::Jump},
    {Op::OrJump, "or.jump", Operand::Jump},
    {Op::Pop, "pop", Operand::None},
    {Op::CopyArray, "copy", Operand::SlotPair},
}};

constexpr bool tableMatchesOps() {
  for (std::size_t i = 0; i < kOps.size(); ++i) {
    if (static_cast<std::size_t>(kOps[i].op) != i) return false;
  }
  return static_cast<std::size_t>(Op::CopyArray) + 1 == kOps.size();
}
static_assert(tableMatchesOps(), "kOps must list every Op in declaration order");

const OpInfo& info(Op op) {
  const OpInfo& i = kOps[static_cast<std::size_t>(op)];
  return i;
}

/// The op of a mnemonic (the first typed variant for slot families), or nullptr. Once per
/// instruction when a tree file is read: buckets by length and first and last letters instead
/// of hashing the whole word.
const OpInfo* findMnemonic(std::string_view m) {
  struct Table {
    std::array<std::array<std::int8_t, 6>, 256> buckets{};
    Table() {
      for (auto& b : buckets) b.fill(-1);
      for (const OpInfo& i : kOps) {
        auto& b = buckets[slot(i.mnemonic)];
        bool placed = false;
        for (auto& entry : b) {
          if (entry >= 0 && kOps[static_cast<std::size_t>(entry)].mnemonic == i.mnemonic) {
            placed = true;  // a later typed variant of the same mnemonic
            break;
          }
          if (entry < 0) {
            entry = static_cast<std::int8_t>(i.op);
            placed = true;
            break;
          }
        }
        if (!placed) throw std::logic_error("findMnemonic: a bucket overflows");
      }
    }
    static std::size_t slot(std::string_view n) {
      return (n.size() * 37 + static_cast<unsigned char>(n.front()) * 5 +
              static_cast<unsigned char>(n.back())) &
             255;
    }
  };
  static const Table table;
  if (m.empty()) return nullptr;
  for (const std::int8_t k : table.buckets[Table::slot(m)]) {
    if (k < 0) break;
    if (detail::sameWord(kOps[static_cast<std::size_t>(k)].mnemonic, m)) {
      return &kOps[static_cast<std::size_t>(k)];
    }
  }
  return nullptr;
}

constexpr std::array<std::string_view, 3> kFields = {"x", "y", "yaw"};

/// Value types of the machine; durations are ints.
enum class VT : std::uint8_t { Bool, Int, Float, Pose, String };

constexpr std::string_view vtName(VT t) {
  constexpr std::array<std::string_view, 5> names = {"bool", "int", "float", "pose", "string"};
  return names[static_cast<int>(t)];
}

int width(VT t) {
  return t == VT::Pose ? 3 : 1;
}

std::optional<VT> scalarVT(BaseType b) {
  switch (b) {
    case BaseType::Bool:
      return VT::Bool;
    case BaseType::Int:
    case BaseType::Duration:
      return VT::Int;
    case BaseType::Float:
      return VT::Float;
    case BaseType::Pose2D:
      return VT::Pose;
    case BaseType::String:
      return VT::String;
    case BaseType::Opaque:
      return std::nullopt;
  }
  return std::nullopt;
}

/// The typed op of a slot-operand family for a value type, e.g. Load + Float -> LoadFloat.
Op typedOp(Op family_first, VT t) {
  constexpr std::array<int, 5> offset = {0, 1, 2, 3, 4};  // Bool Int Float Pose String
  return static_cast<Op>(static_cast<int>(family_first) + offset[static_cast<int>(t)]);
}

VT familyType(Op op, Op family_first) {
  return static_cast<VT>(static_cast<int>(op) - static_cast<int>(family_first));
}

/// Checks a program by abstract interpretation over the stack of value types.
class Verifier {
 public:
  Verifier(const Expression& e, const BlackboardSpec& bb, std::vector<std::int32_t>* widths)
      : e_(e), bb_(bb), widths_(widths) {}

  int run(ExpressionUse use) {
    const std::size_t n = e_.code.size();
    if (widths_) widths_->assign(n, 0);
    bool jumps = false;
    for (const Instr& in : e_.code) jumps |= in.op >= Op::Jump && in.op <= Op::OrJump;
    if (!jumps) {
      // Straight-line code (most conditions): one reusable stack, no join-point table.
      thread_local std::vector<VT> scratch;
      scratch.clear();
      for (pc_ = 0; pc_ < n; ++pc_) step(scratch);
      return finish(scratch, use);
    }
    incoming_.assign(n + 1, std::nullopt);
    std::optional<std::vector<VT>> stack = std::vector<VT>{};
    for (pc_ = 0; pc_ < n; ++pc_) {
      stack = merge(std::move(stack), pc_);
      if (!stack) fail("unreachable instruction");
      step(*stack);
      if (e_.code[pc_].op == Op::Jump) stack.reset();
    }
    stack = merge(std::move(stack), n);
    if (!stack) throw SpecError("expression: the end is unreachable");
    return finish(*stack, use);
  }

 private:
  int finish(const std::vector<VT>& stack, ExpressionUse use) const {
    if (use == ExpressionUse::Condition && (stack.size() != 1 || stack.front() != VT::Bool)) {
      throw SpecError(
          fmt::format("expression: a condition must leave one bool, leaves {}", describe(stack)));
    }
    if (use == ExpressionUse::Script && !stack.empty()) {
      throw SpecError(
          fmt::format("expression: a script must leave nothing, leaves {}", describe(stack)));
    }
    return max_depth_;
  }

  static std::string describe(const std::vector<VT>& s) {
    if (s.empty()) return "nothing";
    std::string out;
    for (VT t : s) out += fmt::format("{}{}", out.empty() ? "" : " ", vtName(t));
    return out;
  }

  std::optional<std::vector<VT>> merge(std::optional<std::vector<VT>> current, std::size_t at) {
    if (incoming_.empty()) return current;
    auto& in = incoming_[at];
    if (!in) return current;
    if (current && *current != *in) {
      fail(fmt::format("stack differs where jumps meet: {} vs {}", describe(*current),
                       describe(*in)));
    }
    return in;
  }

  [[noreturn]] void fail(const std::string& problem) const {
    const std::string_view name =
        pc_ < e_.code.size() ? info(e_.code[pc_].op).mnemonic : std::string_view("end");
    throw SpecError(fmt::format("expression instruction {} ({}): {}", pc_, name, problem));
  }

  VT pop(std::vector<VT>& s) {
    if (s.empty()) fail("stack underflow");
    const VT t = s.back();
    s.pop_back();
    depth_ -= width(t);
    return t;
  }
  void pop(std::vector<VT>& s, VT expected) {
    const VT t = pop(s);
    if (t != expected) fail(fmt::format("expects {}, finds {}", vtName(expected), vtName(t)));
  }
  void push(std::vector<VT>& s, VT t) {
    s.push_back(t);
    depth_ += width(t);
    if (depth_ > max_depth_) max_depth_ = depth_;
  }

  const SlotSpec& slot(std::int32_t index) {
    if (index < 0 || static_cast<std::size_t>(index) >= bb_.slots.size()) {
      fail(fmt::format("slot {} does not exist", index));
    }
    return bb_.slots[static_cast<std::size_t>(index)];
  }
  VT scalarSlot(const Instr& in, Op family) {
    const SlotSpec& s = slot(in.arg);
    const auto t = scalarVT(s.type.base);
    if (s.type.is_array || !t) fail(fmt::format("slot '{}' is not a scalar", s.name));
    if (familyType(in.op, family) != *t) {
      fail(fmt::format("slot '{}' holds {}", s.name, typeName(s.type)));
    }
    return *t;
  }
  VT arraySlot(const Instr& in, Op family) {
    const SlotSpec& s = slot(in.arg);
    if (!s.type.is_array) fail(fmt::format("slot '{}' is not an array", s.name));
    const VT t = *scalarVT(s.type.base);
    if (familyType(in.op, family) != t) {
      fail(fmt::format("slot '{}' holds {}", s.name, typeName(s.type)));
    }
    return t;
  }
  void jump(const Instr& in, const std::vector<VT>& s) {
    if (in.arg < 1 || pc_ + static_cast<std::size_t>(in.arg) > e_.code.size()) {
      fail(fmt::format("jump distance {} leaves the code", in.arg));
    }
    auto& target = incoming_[pc_ + static_cast<std::size_t>(in.arg)];
    if (target && *target != s) fail("stack differs where jumps meet");
    target = s;
  }
  void binary(std::vector<VT>& s, VT operand, VT result) {
    pop(s, operand);
    pop(s, operand);
    push(s, result);
  }

  void step(std::vector<VT>& s) {
    const Instr& in = e_.code[pc_];
    if (static_cast<std::size_t>(in.op) >= kOps.size()) fail("unknown opcode");
    switch (in.op) {
      case Op::PushBool:
        push(s, VT::Bool);
        break;
      case Op::PushInt:
        push(s, VT::Int);
        break;
      case Op::PushFloat:
        push(s, VT::Float);
        break;
      case Op::PushString:
        if (in.arg < 0 || static_cast<std::size_t>(in.arg) >= e_.strings.size()) {
          fail("string constant does not exist");
        }
        push(s, VT::String);
        break;
      case Op::LoadBool:
      case Op::LoadInt:
      case Op::LoadFloat:
      case Op::LoadPose:
      case Op::LoadString:
        push(s, scalarSlot(in, Op::LoadBool));
        break;
      case Op::StoreBool:
      case Op::StoreInt:
      case Op::StoreFloat:
      case Op::StorePose:
      case Op::StoreString:
        pop(s, scalarSlot(in, Op::StoreBool));
        break;
      case Op::IndexBool:
      case Op::IndexInt:
      case Op::IndexFloat:
      case Op::IndexPose:
      case Op::IndexString: {
        const VT t = arraySlot(in, Op::IndexBool);
        pop(s, VT::Int);
        push(s, t);
        break;
      }
      case Op::StoreIndexBool:
      case Op::StoreIndexInt:
      case Op::StoreIndexFloat:
      case Op::StoreIndexPose:
      case Op::StoreIndexString: {
        const VT t = arraySlot(in, Op::StoreIndexBool);
        pop(s, t);
        pop(s, VT::Int);
        break;
      }
      case Op::LenArray: {
        const SlotSpec& sl = slot(in.arg);
        if (!sl.type.is_array) fail(fmt::format("slot '{}' is not an array", sl.name));
        push(s, VT::Int);
        break;
      }
      case Op::LenString:
        pop(s, VT::String);
        push(s, VT::Int);
        break;
      case Op::Field:
        if (in.arg < 0 || in.arg > 2) fail("field must be 0 (x), 1 (y) or 2 (yaw)");
        pop(s, VT::Pose);
        push(s, VT::Float);
        break;
      case Op::MakePose:
        pop(s, VT::Float);
        pop(s, VT::Float);
        pop(s, VT::Float);
        push(s, VT::Pose);
        break;
      case Op::IntToFloat:
        pop(s, VT::Int);
        push(s, VT::Float);
        break;
      case Op::FloatToInt:
        pop(s, VT::Float);
        push(s, VT::Int);
        break;
      case Op::AddI:
      case Op::SubI:
      case Op::MulI:
      case Op::DivI:
      case Op::ModI:
      case Op::MinI:
      case Op::MaxI:
        binary(s, VT::Int, VT::Int);
        break;
      case Op::NegI:
      case Op::AbsI:
        pop(s, VT::Int);
        push(s, VT::Int);
        break;
      case Op::AddF:
      case Op::SubF:
      case Op::MulF:
      case Op::DivF:
      case Op::ModF:
      case Op::MinF:
      case Op::MaxF:
        binary(s, VT::Float, VT::Float);
        break;
      case Op::NegF:
      case Op::AbsF:
        pop(s, VT::Float);
        push(s, VT::Float);
        break;
      case Op::EqI:
      case Op::NeI:
      case Op::LtI:
      case Op::LeI:
      case Op::GtI:
      case Op::GeI:
        binary(s, VT::Int, VT::Bool);
        break;
      case Op::EqF:
      case Op::NeF:
      case Op::LtF:
      case Op::LeF:
      case Op::GtF:
      case Op::GeF:
        binary(s, VT::Float, VT::Bool);
        break;
      case Op::EqB:
      case Op::NeB:
        binary(s, VT::Bool, VT::Bool);
        break;
      case Op::EqS:
      case Op::NeS:
        binary(s, VT::String, VT::Bool);
        break;
      case Op::Not:
        pop(s, VT::Bool);
        push(s, VT::Bool);
        break;
      case Op::Jump:
        jump(in, s);
        break;
      case Op::JumpIfFalse:
        pop(s, VT::Bool);
        jump(in, s);
        break;
      case Op::AndJump:
      case Op::OrJump:
        if (s.empty() || s.back() != VT::Bool) fail("expects a bool on top");
        jump(in, s);
        pop(s, VT::Bool);
        break;
      case Op::Pop: {
        const VT t = pop(s);
        if (widths_) (*widths_)[pc_] = width(t);
        break;
      }
      case Op::CopyArray:
        if (std::string problem = detail::copyArrayProblem(in, bb_); !problem.empty()) {
          fail(problem);
        }
        break;
    }
  }

  const Expression& e_;
  const BlackboardSpec& bb_;
  std::vector<std::int32_t>* widths_;
  std::vector<std::optional<std::vector<VT>>> incoming_;
  std::size_t pc_ = 0;
  int depth_ = 0;
  int max_depth_ = 0;
};

}  // namespace

std::string detail::copyArrayProblem(const Instr& in, const BlackboardSpec& blackboard) {
  const auto exists = [&](std::int64_t index) {
    return index >= 0 && static_cast<std::uint64_t>(index) < blackboard.slots.size();
  };
  if (!exists(in.arg)) return fmt::format("slot {} does not exist", in.arg);
  if (!exists(in.imm)) return fmt::format("slot {} does not exist", in.imm);
  const SlotSpec& to = blackboard.slots[static_cast<std::size_t>(in.arg)];
  const SlotSpec& from = blackboard.slots[static_cast<std::size_t>(in.imm)];
  for (const SlotSpec* s : {&to, &from}) {
    if (!s->type.is_array || s->type.base == BaseType::Opaque) {
      return fmt::format("slot '{}' is not an array", s->name);
    }
  }
  if (to.type != from.type) {
    return fmt::format("slot '{}' holds {}, slot '{}' holds {}", to.name, typeName(to.type),
                       from.name, typeName(from.type));
  }
  return {};
}

int detail::verifyExpression(const Expression& expr, const BlackboardSpec& blackboard,
                             ExpressionUse use, std::vector<std::int32_t>* pop_widths) {
  return Verifier(expr, blackboard, pop_widths).run(use);
}

int verifyExpression(const Expression& expr, const BlackboardSpec& blackboard, ExpressionUse use) {
  return detail::verifyExpression(expr, blackboard, use, nullptr);
}

Expression assembleExpression(std::string_view text, const BlackboardSpec& blackboard) {
  return detail::assembleExpression(text, blackboard, {});
}

Expression detail::assembleExpression(std::string_view text, const BlackboardSpec& blackboard,
                                      SlotFinder finder) {
  Expression e;
  e.code.reserve(static_cast<std::size_t>(std::count(text.begin(), text.end(), ';')) + 1);
  detail::Scanner sc(text);
  int index = 0;
  while (!sc.atEnd()) {
    const std::string_view mnemonic = sc.word();
    if (mnemonic.empty()) throw SpecError(fmt::format("expression: unexpected '{}'", sc.peek()));
    const OpInfo* found = findMnemonic(mnemonic);
    if (!found) throw SpecError(fmt::format("expression: unknown instruction '{}'", mnemonic));
    Instr in{found->op};
    auto where = [&] { return fmt::format("expression instruction {} ({})", index, mnemonic); };
    auto slotOperand = [&] {
      const std::string_view name = sc.word();
      const std::int32_t slot =
          finder.find ? finder.find(finder.context, name) : blackboard.find(name);
      if (slot < 0) throw SpecError(fmt::format("{}: no slot named '{}'", where(), name));
      return slot;
    };
    switch (found->operand) {
      case Operand::None:
        break;
      case Operand::Bool: {
        const Value v = sc.literal();
        if (!v.get<bool>()) throw SpecError(where() + ": expects true or false");
        in.imm = *v.get<bool>() ? 1 : 0;
        break;
      }
      case Operand::Int: {
        if (sc.plainInteger(in.imm)) break;
        const Value v = sc.literal();
        if (!v.get<std::int64_t>()) throw SpecError(where() + ": expects an integer");
        in.imm = *v.get<std::int64_t>();
        break;
      }
      case Operand::Float: {
        if (double f = 0; sc.plainFloat(f)) {
          in.imm = std::bit_cast<std::int64_t>(f);
          break;
        }
        const Value v = sc.literal(ValueType{BaseType::Float, false});
        if (!v.get<double>()) throw SpecError(where() + ": expects a number");
        in.imm = std::bit_cast<std::int64_t>(*v.get<double>());
        break;
      }
      case Operand::String:
        in.arg = static_cast<std::int32_t>(e.strings.size());
        e.strings.push_back(sc.quoted());
        break;
      case Operand::Slot: {
        const std::int32_t slot = slotOperand();
        in.arg = slot;
        if (found->op != Op::LenArray) {
          const SlotSpec& s = blackboard.slots[static_cast<std::size_t>(slot)];
          const auto t = scalarVT(s.type.base);
          if (!t) throw SpecError(fmt::format("{}: slot '{}' is opaque", where(), s.name));
          in.op = typedOp(found->op, *t);
        }
        break;
      }
      case Operand::SlotPair:
        in.arg = slotOperand();
        in.imm = slotOperand();
        break;
      case Operand::Field: {
        const std::string_view name = sc.word();
        in.arg = -1;
        for (std::size_t f = 0; f < kFields.size(); ++f) {
          if (kFields[f] == name) in.arg = static_cast<std::int32_t>(f);
        }
        if (in.arg < 0) throw SpecError(where() + ": field must be x, y or yaw");
        break;
      }
      case Operand::Jump: {
        sc.expect('+');
        const Value v = sc.literal();
        if (!v.get<std::int64_t>()) throw SpecError(where() + ": expects +N");
        in.arg = static_cast<std::int32_t>(*v.get<std::int64_t>());
        break;
      }
    }
    e.code.push_back(in);
    ++index;
    if (!sc.atEnd()) sc.expect(';');
  }
  return e;
}

std::string disassembleExpression(const Expression& expr, const BlackboardSpec& blackboard) {
  std::string out;
  for (const Instr& in : expr.code) {
    if (!out.empty()) out += "; ";
    const OpInfo& i = info(in.op);
    out += i.mnemonic;
    switch (i.operand) {
      case Operand::None:
        break;
      case Operand::Bool:
        out += in.imm ? " true" : " false";
        break;
      case Operand::Int:
        out += fmt::format(" {}", in.imm);
        break;
      case Operand::Float:
        out += ' ';
        out += detail::formatDouble(std::bit_cast<double>(in.imm));
        break;
      case Operand::String:
        out += ' ';
        detail::appendQuoted(out, expr.strings.at(static_cast<std::size_t>(in.arg)));
        break;
      case Operand::Slot:
        out += ' ';
        out += blackboard.slots.at(static_cast<std::size_t>(in.arg)).name;
        break;
      case Operand::SlotPair:
        out += ' ';
        out += blackboard.slots.at(static_cast<std::size_t>(in.arg)).name;
        out += ' ';
        out += blackboard.slots.at(static_cast<std::size_t>(in.imm)).name;
        break;
      case Operand::Field:
        out += ' ';
        out += kFields.at(static_cast<std::size_t>(in.arg));
        break;
      case Operand::Jump:
        out += fmt::format(" +{}", in.arg);
        break;
    }
  }
  return out;
}

}  // namespace canopy::format
