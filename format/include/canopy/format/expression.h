#pragma once

/// Compiled expressions: a small typed stack machine over blackboard slots and constants.
///
/// The compiler lowers a checked `.task` expression (`battery < 0.2 && !docked`,
/// `i = (i + 1) % len(goals)`, `goals[i].x`, `Pose2D(x, y, 0.0)`) to a straight, forward-only
/// sequence of typed instructions. Types are fixed when the tree is loaded (verifyExpression),
/// so evaluation does no type test, no string lookup and no allocation for scalar values.
///
/// Machine model: a stack of 8-byte cells. bool, int, float and duration (as int nanoseconds)
/// take one cell, a Pose2D three (x, y, yaw; yaw on top), a string one (a pointer to the string in
/// the blackboard or the expression's string table). Jumps only go forward, so every expression
/// terminates. A Condition's code leaves exactly one bool; a Script's code leaves nothing (its
/// effect is its stores).
///
/// Runtime failures — integer or float division or modulo by zero, INT64_MIN / -1, an index out
/// of range — stop the evaluation: the node returns FAILURE and the engine reports the problem
/// once per node.
///
/// The instruction set is listed once, in instructions.def; `kInstructions` is its table.
///
/// Assembly text (the tree file and TreeBuilder use it; the disassembler writes it back
/// identically): instructions separated by ';'. Operands are slot names, literals or a forward
/// jump distance "+N" (N = 1 is the next instruction).
///
///   push.b true|false   push.i 42   push.f 0.5   push.s "text"
///   load SLOT           store SLOT          (typed by the slot: bool, int, float, duration, pose,
///                                            string; durations behave as int nanoseconds)
///   index ARRAY         store.index ARRAY   (stack: index [, value]; typed by the element type)
///   len ARRAY           len.s
///   copy DEST SOURCE    (DEST = SOURCE, whole arrays of one element type; the stack is
///                        untouched; no allocation when DEST's capacity suffices)
///   field x|y|yaw       pose (3 floats -> Pose2D)    itof    ftoi (truncates)
///   add.i sub.i mul.i div.i mod.i neg.i abs.i min.i max.i   (and the same with .f)
///   eq.i ne.i lt.i le.i gt.i ge.i   eq.f ... ge.f   eq.b ne.b   eq.s ne.s   not
///   jump +N   jfalse +N (pops)   and.jump +N / or.jump +N (short-circuit: if the top is
///   false / true jump and keep it, else pop it)   pop
///
/// Example, `battery < 0.2 && !docked`:
///   load battery; push.f 0.2; lt.f; and.jump +3; load docked; not

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "canopy/format/value.h"

namespace canopy::format {

struct BlackboardSpec;

/// The instructions, in opcode order: one row each in instructions.def.
enum class Op : std::uint8_t {
#define CANOPY_INSTRUCTION(op, ...) op,
#include "canopy/format/instructions.def"
};

inline constexpr std::size_t kInstructionCount = [] {
  std::size_t n = 0;
#define CANOPY_INSTRUCTION(...) ++n;
#include "canopy/format/instructions.def"
  return n;
}();

/// What an instruction's operand is (instructions.def explains each).
enum class Operand : std::uint8_t {
  None,
  Bool,
  Int,
  Float,
  String,
  ScalarSlot,
  ElementSlot,
  ArraySlot,
  ArrayPair,
  Field,
  Jump,
};

/// A value on the machine's stack; durations are ints, a Pose is one value of three cells.
/// None: no value; Any: whatever is on top (Pop).
enum class StackType : std::uint8_t { None, Bool, Int, Float, Pose, String, Any };

/// Where control goes after an instruction (instructions.def explains each).
enum class Flow : std::uint8_t { Next, Jump, Branch, ShortCircuit };

/// One row of instructions.def.
struct InstructionInfo {
  Op op;
  std::string_view mnemonic;
  Operand operand;
  StackType slot;  ///< What a ScalarSlot or ElementSlot op needs its slot to hold.
  Flow flow;
  StackType push;
  std::array<StackType, 3> pops;  ///< The top of the stack last; unused entries are None.
};

inline constexpr std::array<InstructionInfo, kInstructionCount> kInstructions = [] {
  using enum StackType;
  using enum Flow;
  return std::array<InstructionInfo, kInstructionCount>{{
#define CANOPY_INSTRUCTION(op_, mnemonic_, operand_, slot_, flow_, push_, ...) \
  {Op::op_, mnemonic_, Operand::operand_, slot_, flow_, push_, {__VA_ARGS__}},
#include "canopy/format/instructions.def"
  }};
}();

/// Whether `op` is an opcode of the instruction set (an `Instr` built by hand may hold any
/// byte).
constexpr bool isInstruction(Op op) {
  return static_cast<std::size_t>(op) < kInstructionCount;
}

/// The row of `op`; `op` must be an instruction.
constexpr const InstructionInfo& instructionInfo(Op op) {
  return kInstructions[static_cast<std::size_t>(op)];
}

/// The stack type of a scalar blackboard value, or None for an opaque one.
constexpr StackType stackTypeOf(BaseType base) {
  switch (base) {
    case BaseType::Bool:
      return StackType::Bool;
    case BaseType::Int:
    case BaseType::Duration:
      return StackType::Int;
    case BaseType::Float:
      return StackType::Float;
    case BaseType::Pose2D:
      return StackType::Pose;
    case BaseType::String:
      return StackType::String;
    case BaseType::Opaque:
      return StackType::None;
  }
  return StackType::None;
}

/// The variant of slot op `op` (any of its family, e.g. LoadBool) for a slot whose values are
/// `base`: (LoadBool, Float) -> LoadFloat, (StoreIndexBool, Duration) -> StoreIndexInt; `op`
/// itself when it is no typed slot op; nullopt when the family has no variant for `base`
/// (an opaque slot).
std::optional<Op> slotTyped(Op op, BaseType base);

/// One instruction, 16 bytes. `arg` is a slot index (slot operands, ArrayPair's destination),
/// a string-table index (PushString), a field number 0..2 (Field) or a forward jump distance
/// (jumps). `imm` holds PushBool/PushInt's value, PushFloat's bits (std::bit_cast<double>) or
/// ArrayPair's source slot.
struct Instr {
  Op op;
  /// The slot operand's base type, for the engine: it fills it when it links verified code,
  /// so the int ops it runs can tell a Duration slot (std::chrono) from a plain int, and
  /// ArraySlot and ArrayPair ops know their element type. The format itself neither writes
  /// nor reads it (a slot's index already names its type); it is Bool (0) in a TreeSpec.
  BaseType slot_base = BaseType::Bool;
  std::uint16_t padding = 0;  ///< Always 0: no uninitialised bytes in a compared instruction.
  std::int32_t arg = 0;
  std::int64_t imm = 0;
  friend bool operator==(const Instr&, const Instr&) = default;
};
static_assert(sizeof(Instr) == 16);

struct Expression {
  std::vector<Instr> code;
  std::vector<std::string> strings;  ///< PushString constants.
  std::string source;                ///< The `.task` text, for diagnostics; may be empty.
  friend bool operator==(const Expression&, const Expression&) = default;
};

/// What the code must leave on the stack.
enum class ExpressionUse : std::uint8_t { Condition, Script };

/// Checks types, slot references, string indices, jump targets and the final stack. Returns the
/// maximum stack depth in cells. Throws SpecError("instruction N (op): problem").
int verifyExpression(const Expression& expr, const BlackboardSpec& blackboard, ExpressionUse use);

/// Parses the assembly text above; slot names resolve against `blackboard`. Throws SpecError.
Expression assembleExpression(std::string_view text, const BlackboardSpec& blackboard);

/// Writes the assembly text; assembleExpression(disassemble(e)) == e (source aside).
std::string disassembleExpression(const Expression& expr, const BlackboardSpec& blackboard);

}  // namespace canopy::format
