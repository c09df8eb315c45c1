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

/// The row of an opcode that may not be one (code built by hand), for error messages.
std::string_view mnemonicOf(Op op) {
  return isInstruction(op) ? instructionInfo(op).mnemonic : std::string_view("unknown opcode");
}

/// kSlotTyped[op][t]: the op of op's mnemonic whose slot holds t, or op itself for an op
/// without typed variants; kInstructionCount where the family has no variant for t.
constexpr auto kSlotTyped = [] {
  constexpr std::size_t kTypes = static_cast<std::size_t>(StackType::Any) + 1;
  std::array<std::array<std::uint8_t, kTypes>, kInstructionCount> table{};
  for (std::size_t op = 0; op < kInstructionCount; ++op) {
    const InstructionInfo& row = kInstructions[op];
    for (std::size_t t = 0; t < kTypes; ++t) {
      table[op][t] = row.slot == StackType::None ? static_cast<std::uint8_t>(op)
                                                 : static_cast<std::uint8_t>(kInstructionCount);
    }
    if (row.slot == StackType::None) continue;
    for (const InstructionInfo& variant : kInstructions) {
      if (variant.mnemonic == row.mnemonic) {
        table[op][static_cast<std::size_t>(variant.slot)] = static_cast<std::uint8_t>(variant.op);
      }
    }
  }
  return table;
}();

/// The rows agree with what the assembler, the verifier and the engine assume of them.
constexpr bool tableIsConsistent() {
  for (std::size_t i = 0; i < kInstructionCount; ++i) {
    const InstructionInfo& row = kInstructions[i];
    if (static_cast<std::size_t>(row.op) != i || row.mnemonic.empty()) return false;
    const bool typed_slot =
        row.operand == Operand::ScalarSlot || row.operand == Operand::ElementSlot;
    if (typed_slot != (row.slot != StackType::None) || row.slot == StackType::Any) return false;
    if ((row.flow != Flow::Next) != (row.operand == Operand::Jump)) return false;
    // Pops are packed at the front, so the verifier can pop from the last one down.
    for (std::size_t k = 1; k < row.pops.size(); ++k) {
      if (row.pops[k - 1] == StackType::None && row.pops[k] != StackType::None) return false;
    }
    if (row.push == StackType::Any) return false;
    // One mnemonic is one family: same operand, and one variant per slot type.
    for (std::size_t j = 0; j < i; ++j) {
      if (kInstructions[j].mnemonic != row.mnemonic) continue;
      if (kInstructions[j].operand != row.operand || !typed_slot ||
          kInstructions[j].slot == row.slot) {
        return false;
      }
    }
  }
  return true;
}
static_assert(tableIsConsistent(), "instructions.def: a row breaks the table's rules");

/// The op of a mnemonic (the first typed variant for slot families), or nullptr. Once per
/// instruction when a tree file is read: buckets by length and first and last letters instead
/// of hashing the whole word.
const InstructionInfo* findMnemonic(std::string_view m) {
  struct Table {
    std::array<std::array<std::int8_t, 6>, 256> buckets{};
    Table() {
      for (auto& b : buckets) b.fill(-1);
      for (const InstructionInfo& i : kInstructions) {
        auto& b = buckets[slot(i.mnemonic)];
        bool placed = false;
        for (auto& entry : b) {
          if (entry >= 0 && kInstructions[static_cast<std::size_t>(entry)].mnemonic == i.mnemonic) {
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
  static const Table kTable;
  if (m.empty()) return nullptr;
  for (const std::int8_t k : kTable.buckets[Table::slot(m)]) {
    if (k < 0) break;
    if (detail::sameWord(kInstructions[static_cast<std::size_t>(k)].mnemonic, m)) {
      return &kInstructions[static_cast<std::size_t>(k)];
    }
  }
  return nullptr;
}

constexpr std::array<std::string_view, 3> kFields = {"x", "y", "yaw"};

using ST = StackType;

constexpr std::string_view typeName(ST t) {
  constexpr std::array<std::string_view, 7> kNames = {"nothing", "bool",   "int", "float",
                                                      "pose",    "string", "any"};
  return kNames[static_cast<std::size_t>(t)];
}

int width(ST t) {
  return t == ST::Pose ? 3 : 1;
}

/// Checks a program by abstract interpretation over the stack of value types, each
/// instruction by its row of instructions.def.
class Verifier {
 public:
  Verifier(const Expression& e, const BlackboardSpec& bb, std::vector<std::int32_t>* widths)
      : e_(e), bb_(bb), widths_(widths) {}

  int run(ExpressionUse use) {
    const std::size_t n = e_.code.size();
    if (widths_) widths_->assign(n, 0);
    bool jumps = false;
    for (const Instr& in : e_.code) {
      jumps |= isInstruction(in.op) && instructionInfo(in.op).flow != Flow::Next;
    }
    if (!jumps) {
      // Straight-line code (most conditions): one reusable stack, no join-point table.
      thread_local std::vector<ST> scratch;
      scratch.clear();
      for (pc_ = 0; pc_ < n; ++pc_) step(scratch);
      return finish(scratch, use);
    }
    incoming_.assign(n + 1, std::nullopt);
    std::optional<std::vector<ST>> stack = std::vector<ST>{};
    for (pc_ = 0; pc_ < n; ++pc_) {
      stack = merge(std::move(stack), pc_);
      if (!stack) fail("unreachable instruction");
      step(*stack);
      if (instructionInfo(e_.code[pc_].op).flow == Flow::Jump) stack.reset();
    }
    stack = merge(std::move(stack), n);
    if (!stack) throw SpecError("expression: the end is unreachable");
    return finish(*stack, use);
  }

 private:
  int finish(const std::vector<ST>& stack, ExpressionUse use) const {
    if (use == ExpressionUse::Condition && (stack.size() != 1 || stack.front() != ST::Bool)) {
      throw SpecError(
          fmt::format("expression: a condition must leave one bool, leaves {}", describe(stack)));
    }
    if (use == ExpressionUse::Script && !stack.empty()) {
      throw SpecError(
          fmt::format("expression: a script must leave nothing, leaves {}", describe(stack)));
    }
    return max_depth_;
  }

  static std::string describe(const std::vector<ST>& s) {
    if (s.empty()) return "nothing";
    std::string out;
    for (ST t : s) out += fmt::format("{}{}", out.empty() ? "" : " ", typeName(t));
    return out;
  }

  std::optional<std::vector<ST>> merge(std::optional<std::vector<ST>> current, std::size_t at) {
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
        pc_ < e_.code.size() ? mnemonicOf(e_.code[pc_].op) : std::string_view("end");
    throw SpecError(fmt::format("expression instruction {} ({}): {}", pc_, name, problem));
  }

  ST pop(std::vector<ST>& s) {
    if (s.empty()) fail("stack underflow");
    const ST t = s.back();
    s.pop_back();
    depth_ -= width(t);
    return t;
  }
  void pop(std::vector<ST>& s, ST expected) {
    const ST t = pop(s);
    if (t != expected) fail(fmt::format("expects {}, finds {}", typeName(expected), typeName(t)));
  }
  void push(std::vector<ST>& s, ST t) {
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
  void typedSlot(const Instr& in, const InstructionInfo& row) {
    const SlotSpec& s = slot(in.arg);
    const bool element = row.operand == Operand::ElementSlot;
    if (element && !s.type.is_array) fail(fmt::format("slot '{}' is not an array", s.name));
    if (!element && (s.type.is_array || s.type.base == BaseType::Opaque)) {
      fail(fmt::format("slot '{}' is not a scalar", s.name));
    }
    if (stackTypeOf(s.type.base) != row.slot) {
      fail(fmt::format("slot '{}' holds {}", s.name, format::typeName(s.type)));
    }
  }
  void jump(const Instr& in, const std::vector<ST>& s) {
    if (in.arg < 1 || pc_ + static_cast<std::size_t>(in.arg) > e_.code.size()) {
      fail(fmt::format("jump distance {} leaves the code", in.arg));
    }
    auto& target = incoming_[pc_ + static_cast<std::size_t>(in.arg)];
    if (target && *target != s) fail("stack differs where jumps meet");
    target = s;
  }

  void checkOperand(const Instr& in, const InstructionInfo& row) {
    switch (row.operand) {
      case Operand::None:
      case Operand::Bool:
      case Operand::Int:
      case Operand::Float:
      case Operand::Jump:  // checked where the jump is taken
        break;
      case Operand::String:
        if (in.arg < 0 || static_cast<std::size_t>(in.arg) >= e_.strings.size()) {
          fail("string constant does not exist");
        }
        break;
      case Operand::ScalarSlot:
      case Operand::ElementSlot:
        typedSlot(in, row);
        break;
      case Operand::ArraySlot: {
        const SlotSpec& s = slot(in.arg);
        if (!s.type.is_array) fail(fmt::format("slot '{}' is not an array", s.name));
        break;
      }
      case Operand::ArrayPair:
        if (std::string problem = detail::copyArrayProblem(in, bb_); !problem.empty()) {
          fail(problem);
        }
        break;
      case Operand::Field:
        if (in.arg < 0 || in.arg > 2) fail("field must be 0 (x), 1 (y) or 2 (yaw)");
        break;
    }
  }

  void step(std::vector<ST>& s) {
    const Instr& in = e_.code[pc_];
    if (!isInstruction(in.op)) fail("unknown opcode");
    const InstructionInfo& row = instructionInfo(in.op);
    checkOperand(in, row);
    if (row.flow == Flow::ShortCircuit) {
      // The jump keeps the bool it tests; falling through pops it.
      if (s.empty() || s.back() != ST::Bool) fail("expects a bool on top");
      jump(in, s);
    }
    for (std::size_t k = row.pops.size(); k-- > 0;) {
      const ST expected = row.pops[k];
      if (expected == ST::None) continue;
      if (expected != ST::Any) {
        pop(s, expected);
        continue;
      }
      const ST t = pop(s);
      if (widths_) (*widths_)[pc_] = width(t);
    }
    if (row.push != ST::None) push(s, row.push);
    if (row.flow == Flow::Jump || row.flow == Flow::Branch) jump(in, s);
  }

  const Expression& e_;
  const BlackboardSpec& bb_;
  std::vector<std::int32_t>* widths_;
  std::vector<std::optional<std::vector<ST>>> incoming_;
  std::size_t pc_ = 0;
  int depth_ = 0;
  int max_depth_ = 0;
};

}  // namespace

std::optional<Op> slotTyped(Op op, BaseType base) {
  if (!isInstruction(op)) return std::nullopt;
  const std::uint8_t typed =
      kSlotTyped[static_cast<std::size_t>(op)][static_cast<std::size_t>(stackTypeOf(base))];
  if (typed == kInstructionCount) return std::nullopt;
  return static_cast<Op>(typed);
}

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
    const InstructionInfo* found = findMnemonic(mnemonic);
    if (!found) throw SpecError(fmt::format("expression: unknown instruction '{}'", mnemonic));
    Instr in{found->op};
    auto where = [&] { return fmt::format("expression instruction {} ({})", index, mnemonic); };
    auto slot_operand = [&] {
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
      case Operand::ScalarSlot:
      case Operand::ElementSlot: {
        in.arg = slot_operand();
        const SlotSpec& s = blackboard.slots[static_cast<std::size_t>(in.arg)];
        const std::optional<Op> typed = slotTyped(found->op, s.type.base);
        if (!typed) throw SpecError(fmt::format("{}: slot '{}' is opaque", where(), s.name));
        in.op = *typed;
        break;
      }
      case Operand::ArraySlot:
        in.arg = slot_operand();
        break;
      case Operand::ArrayPair:
        in.arg = slot_operand();
        in.imm = slot_operand();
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
    if (!isInstruction(in.op)) {
      throw SpecError(
          fmt::format("expression: opcode {} is no instruction", static_cast<int>(in.op)));
    }
    const InstructionInfo& i = instructionInfo(in.op);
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
      case Operand::ScalarSlot:
      case Operand::ElementSlot:
      case Operand::ArraySlot:
        out += ' ';
        out += blackboard.slots.at(static_cast<std::size_t>(in.arg)).name;
        break;
      case Operand::ArrayPair:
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
