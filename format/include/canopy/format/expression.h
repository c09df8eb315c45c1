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

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace canopy::format {

struct BlackboardSpec;

enum class Op : std::uint8_t {
  PushBool,
  PushInt,
  PushFloat,
  PushString,
  LoadBool,
  LoadInt,
  LoadFloat,
  LoadPose,
  LoadString,
  StoreBool,
  StoreInt,
  StoreFloat,
  StorePose,
  StoreString,
  IndexBool,
  IndexInt,
  IndexFloat,
  IndexPose,
  IndexString,
  StoreIndexBool,
  StoreIndexInt,
  StoreIndexFloat,
  StoreIndexPose,
  StoreIndexString,
  LenArray,
  LenString,
  Field,
  MakePose,
  IntToFloat,
  FloatToInt,
  AddI,
  SubI,
  MulI,
  DivI,
  ModI,
  NegI,
  AbsI,
  MinI,
  MaxI,
  AddF,
  SubF,
  MulF,
  DivF,
  ModF,
  NegF,
  AbsF,
  MinF,
  MaxF,
  EqI,
  NeI,
  LtI,
  LeI,
  GtI,
  GeI,
  EqF,
  NeF,
  LtF,
  LeF,
  GtF,
  GeF,
  EqB,
  NeB,
  EqS,
  NeS,
  Not,
  Jump,
  JumpIfFalse,
  AndJump,
  OrJump,
  Pop,
  CopyArray,
};

/// One instruction, 16 bytes. `arg` is a slot index (load/store/index/len, CopyArray's
/// destination), a string-table index (PushString), a field number 0..2 (Field) or a forward
/// jump distance (jumps). `imm` holds PushBool/PushInt's value, PushFloat's bits
/// (std::bit_cast<double>) or CopyArray's source slot.
struct Instr {
  Op op;
  std::uint8_t reserved0 = 0;
  std::uint16_t reserved1 = 0;
  std::int32_t arg = 0;
  std::int64_t imm = 0;
  friend bool operator==(const Instr&, const Instr&) = default;
};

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
