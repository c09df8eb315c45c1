#include "canopy/format/expression.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "canopy/format/tree_format.h"
#include "test_support.h"

namespace canopy::engine {

using namespace canopy::format;
namespace {

using S = NodeStatus;

/// A one-condition tree over a small blackboard, to evaluate expressions.
struct ExpressionFixture : EngineFixture {
  TreeBuilder builder{"expr"};
  ExpressionFixture() {
    builder.slot("i", std::int64_t{7})
        .slot("n", std::int64_t{0})
        .slot("x", 2.5)
        .slot("flag", true)
        .slot("name", std::string("robot1"))
        .slot("wait", Duration{std::chrono::milliseconds(3)})
        .slot("p", Pose2D{1, 2, 0.5})
        .slot("goals", Value(std::vector<Pose2D>{{1, 0, 0}, {4, 5, 6}}))
        .slot("speeds", Value(std::vector<double>{0.5, 1.5}))
        .slot("waits", Value(std::vector<Duration>{Duration{10}, Duration{20}}))
        .slot("flags", Value(std::vector<bool>{false, true}))
        .slot("names", Value(std::vector<std::string>{"a", "b"}))
        .slot("out_i", std::int64_t{0})
        .slot("out_f", 0.0)
        .slot("out_p", Pose2D{})
        .slot("out_s", std::string())
        .slot("copy_p", Value(std::vector<Pose2D>{}))
        .slot("copy_f", Value(std::vector<double>{9.0, 9.0, 9.0, 9.0}))
        .slot("copy_w", Value(std::vector<Duration>{}))
        .slot("copy_b", Value(std::vector<bool>{}))
        .slot("copy_s", Value(std::vector<std::string>{}));
  }
  S condition(std::string_view code) {
    TreeBuilder b = builder;
    b.condition("c", code);
    auto tree = make(b);
    return tree->tickOnce();
  }
  std::unique_ptr<Tree> script(std::string_view code) {
    TreeBuilder b = builder;
    b.script("s", code);
    auto tree = make(b);
    last = tree->tickOnce();
    return tree;
  }
  S last = S::Idle;
};

TEST(Expression, ComparesAndCombinesWithShortCircuit) {
  ExpressionFixture f;
  EXPECT_EQ(f.condition("load x; push.f 0.2; lt.f"), S::Failure);
  EXPECT_EQ(f.condition("load x; push.f 2.5; ge.f; and.jump +3; load flag; not"), S::Failure);
  EXPECT_EQ(f.condition("load x; push.f 2.5; ge.f; and.jump +3; load flag; not; not"), S::Success);
  // The right side would fail (index 5 out of range) but is never evaluated.
  EXPECT_EQ(f.condition("push.b false; and.jump +5; push.i 5; index speeds; push.f 0.0; gt.f"),
            S::Failure);
  EXPECT_EQ(f.condition("push.b true; or.jump +5; push.i 5; index speeds; push.f 0.0; gt.f"),
            S::Success);
  EXPECT_EQ(f.condition("load name; push.s \"robot1\"; eq.s"), S::Success);
  EXPECT_EQ(f.condition("load wait; push.i 3000000; eq.i"), S::Success);
  EXPECT_EQ(f.condition("load i; push.i 7; eq.i; jfalse +3; push.b true; jump +2; push.b false"),
            S::Success);
  EXPECT_TRUE(f.diagnostics.empty());
}

TEST(Expression, ArithmeticBuiltinsIndexingAndFields) {
  ExpressionFixture f;
  auto t = f.script("load i; push.i 1; add.i; push.i 2; len goals; add.i; mod.i; store out_i");
  EXPECT_EQ(t->blackboard().get<std::int64_t>("out_i"), 0);  // (7 + 1) % 4
  t = f.script("push.i -9; abs.i; push.i 4; min.i; push.i 3; max.i; store out_i");
  EXPECT_EQ(t->blackboard().get<std::int64_t>("out_i"), 4);
  t = f.script("push.i 1; index goals; field y; load p; field x; add.f; store out_f");
  EXPECT_DOUBLE_EQ(t->blackboard().get<double>("out_f"), 6.0);
  t = f.script(
      "load x; push.i 2; itof; mul.f; push.f 1.0; load x; neg.f; abs.f; pose; store out_p");
  EXPECT_EQ(t->blackboard().get<Pose2D>("out_p"), (Pose2D{5.0, 1.0, 2.5}));
  t = f.script("push.i 1; index waits; push.i 1; index names; len.s; add.i; store out_i");
  EXPECT_EQ(t->blackboard().get<std::int64_t>("out_i"), 21);
  t = f.script(
      "push.i 0; load p; store.index goals; push.i 0; push.b true; store.index flags; "
      "push.i 1; push.s \"z\"; store.index names");
  EXPECT_EQ(t->blackboard().get<std::vector<Pose2D>>("goals")[0], (Pose2D{1, 2, 0.5}));
  EXPECT_TRUE(t->blackboard().get<std::vector<bool>>("flags")[0]);
  EXPECT_EQ(t->blackboard().get<std::vector<std::string>>("names")[1], "z");
  t = f.script("push.f 7.9; ftoi; push.f 7.5; push.f 2.0; mod.f; ftoi; sub.i; store out_i");
  EXPECT_EQ(t->blackboard().get<std::int64_t>("out_i"), 6);
  t = f.script("load name; store out_s; push.i 0; index speeds; pop");
  EXPECT_EQ(t->blackboard().get<std::string>("out_s"), "robot1");
  EXPECT_EQ(f.last, S::Success);
}

TEST(Expression, RuntimeFailuresFailTheNodeAndAreReportedOnce) {
  ExpressionFixture f;
  TreeBuilder b = f.builder;
  b.sequence("root").script("div", "push.i 1; load n; div.i; store out_i", "out_i = 1 / n").end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Failure);
  EXPECT_EQ(tree->tickOnce(), S::Failure);
  ASSERT_EQ(f.diagnostics.size(), 1u);
  EXPECT_EQ(f.diagnostics[0].path, "root/div");
  EXPECT_EQ(f.diagnostics[0].message, "expression `out_i = 1 / n` failed: division by zero");

  f.diagnostics.clear();
  f.script("push.i 2; index goals; store out_p");
  EXPECT_EQ(f.last, S::Failure);
  f.script("push.i 1; load n; mod.i; store out_i");
  EXPECT_EQ(f.last, S::Failure);
  f.script("load x; push.f 0.0; div.f; store out_f");
  EXPECT_EQ(f.last, S::Failure);
  f.script("push.i 9223372036854775807; push.i 1; add.i; store out_i");
  EXPECT_EQ(f.last, S::Failure);
  f.script("push.i -1; push.b true; store.index flags");
  EXPECT_EQ(f.last, S::Failure);
  ASSERT_EQ(f.diagnostics.size(), 5u);
  EXPECT_NE(f.diagnostics[0].message.find("index out of range"), std::string::npos);
  EXPECT_NE(f.diagnostics[1].message.find("modulo by zero"), std::string::npos);
  EXPECT_NE(f.diagnostics[3].message.find("overflow"), std::string::npos);
}

TEST(Expression, TheVerifierRejectsIllTypedCode) {
  ExpressionFixture f;
  const BlackboardSpec& bb = f.builder.blackboard();
  auto rejects = [&](std::string_view code, ExpressionUse use, std::string_view why) {
    try {
      verifyExpression(assembleExpression(code, bb), bb, use);
      ADD_FAILURE() << code << " was accepted";
    } catch (const SpecError& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  };
  rejects("load x; push.i 1; add.i", ExpressionUse::Condition, "expects int, finds float");
  rejects("add.i", ExpressionUse::Script, "stack underflow");
  rejects("push.b true", ExpressionUse::Script, "must leave nothing");
  rejects("push.i 1", ExpressionUse::Condition, "must leave one bool");
  rejects("push.b true; jump +5", ExpressionUse::Condition, "leaves the code");
  rejects("push.b true; and.jump +2; push.i 1", ExpressionUse::Condition, "stack differs");
  rejects("push.i 0; index x", ExpressionUse::Script, "not an array");
  EXPECT_EQ(
      verifyExpression(assembleExpression("load p; load p; pop; field x; push.f 1.0; gt.f", bb), bb,
                       ExpressionUse::Condition),
      6);
  EXPECT_THROW(assembleExpression("load nope", bb), SpecError);
  EXPECT_THROW(assembleExpression("frobnicate", bb), SpecError);
}

TEST(Expression, CopyCopiesAWholeArrayThatLaterWritesToTheSourceLeaveAlone) {
  ExpressionFixture f;
  auto t = f.script(
      "copy copy_p goals; copy copy_f speeds; copy copy_w waits; copy copy_b flags; "
      "copy copy_s names; "
      "push.i 0; load p; store.index goals; push.i 1; push.f 7.0; store.index speeds; "
      "push.i 0; push.i 99; store.index waits; push.i 1; push.b false; store.index flags; "
      "push.i 0; push.s \"z\"; store.index names");
  ASSERT_EQ(f.last, S::Success);
  Blackboard& bb = t->blackboard();
  EXPECT_EQ(bb.get<std::vector<Pose2D>>("copy_p"), (std::vector<Pose2D>{{1, 0, 0}, {4, 5, 6}}));
  EXPECT_EQ(bb.get<std::vector<Pose2D>>("goals")[0], (Pose2D{1, 2, 0.5}));
  // The destination was longer: it takes the source's length, not just its first elements.
  EXPECT_EQ(bb.get<std::vector<double>>("copy_f"), (std::vector<double>{0.5, 1.5}));
  EXPECT_EQ(bb.get<std::vector<double>>("speeds")[1], 7.0);
  EXPECT_EQ(bb.get<std::vector<Duration>>("copy_w"),
            (std::vector<Duration>{Duration{10}, Duration{20}}));
  EXPECT_EQ(bb.get<std::vector<bool>>("copy_b"), (std::vector<bool>{false, true}));
  EXPECT_EQ(bb.get<std::vector<std::string>>("copy_s"), (std::vector<std::string>{"a", "b"}));
  // A copy onto itself changes nothing; the copy reads as an array in later instructions.
  EXPECT_EQ(f.condition("copy goals goals; copy copy_p goals; len copy_p; push.i 2; eq.i"),
            S::Success);
  EXPECT_TRUE(f.diagnostics.empty());
}

TEST(Expression, CopyOnlyJoinsTwoArraySlotsOfOneType) {
  ExpressionFixture f;
  const BlackboardSpec& bb = f.builder.blackboard();
  auto rejects = [&](const Expression& e, std::string_view why) {
    try {
      verifyExpression(e, bb, ExpressionUse::Script);
      ADD_FAILURE() << disassembleExpression(e, bb) << " was accepted";
    } catch (const SpecError& error) {
      EXPECT_NE(std::string(error.what()).find(why), std::string::npos) << error.what();
    }
  };
  rejects(assembleExpression("copy copy_f x", bb), "slot 'x' is not an array");
  rejects(assembleExpression("copy i speeds", bb), "slot 'i' is not an array");
  rejects(assembleExpression("copy copy_f goals", bb), "slot 'copy_f' holds float[]");
  rejects(assembleExpression("copy waits speeds", bb), "holds duration[]");
  Expression missing = assembleExpression("copy copy_f speeds", bb);
  missing.code[0].imm = 1000;
  rejects(missing, "slot 1000 does not exist");
  missing.code[0].imm = -1;
  rejects(missing, "slot -1 does not exist");
  missing = assembleExpression("copy copy_f speeds", bb);
  missing.code[0].arg = 1000;
  rejects(missing, "slot 1000 does not exist");
  EXPECT_EQ(
      verifyExpression(assembleExpression("copy copy_f speeds", bb), bb, ExpressionUse::Script), 0);
  EXPECT_THROW(assembleExpression("copy copy_f", bb), SpecError);
  EXPECT_THROW(assembleExpression("copy copy_f nope", bb), SpecError);
}

TEST(Expression, ATreeRefusesACopyFromAScalarEvenWhenASameShapedCopyWasVerified) {
  // Checking a spec verifies each expression shape once; CopyArray's source slot (in `imm`) is
  // part of the shape, so the second copy is verified on its own and refused.
  ExpressionFixture f;
  TreeBuilder b = f.builder;
  b.sequence("root").script("ok", "copy copy_f speeds").script("bad", "copy copy_f x").end();
  try {
    f.make(b);
    ADD_FAILURE() << "a copy from a scalar slot was loaded";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("node 2 'bad'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("slot 'x' is not an array"), std::string::npos)
        << e.what();
  }
  // The same through the tree format, which seals what it accepts.
  const std::string text =
      writeTree(TreeBuilder(f.builder).sequence("root").script("ok", "copy copy_f speeds").build());
  std::string bad = text;
  bad += "  Script bad {copy copy_f x}\n";
  EXPECT_THROW(readTree(bad), SpecError);
}

TEST(Expression, DisassemblyReadsBackToTheSameCode) {
  ExpressionFixture f;
  const BlackboardSpec& bb = f.builder.blackboard();
  const std::string text =
      "load x; push.f 0.1; lt.f; and.jump +4; load name; push.s \"a \\\"q\\\"\"; ne.s; "
      "push.i -3; pop; push.b false; or.jump +2; not; copy copy_p goals; copy names names";
  const Expression e = assembleExpression(text, bb);
  EXPECT_EQ(disassembleExpression(e, bb), text);
  EXPECT_EQ(assembleExpression(disassembleExpression(e, bb), bb), e);
}

/// Code that leaves a value of type `t`.
std::string pushOf(StackType t) {
  switch (t) {
    case StackType::Bool:
      return "push.b true";
    case StackType::Float:
      return "push.f 1.0";
    case StackType::Pose:
      return "push.f 0.0; push.f 0.0; push.f 0.0; pose";
    case StackType::String:
      return "push.s \"z\"";
    default:
      return "push.i 1";
  }
}

/// A slot of the fixture for an instruction's operand: a scalar or an array of `t`.
std::string slotFor(Operand operand, StackType t) {
  if (operand == Operand::ArraySlot) return "speeds";
  if (operand == Operand::ArrayPair) return "copy_f speeds";
  const bool array = operand == Operand::ElementSlot;
  switch (t) {
    case StackType::Bool:
      return array ? "flags" : "flag";
    case StackType::Int:
      return array ? "waits" : "i";  // a Duration array: the int ops' other half
    case StackType::Float:
      return array ? "speeds" : "x";
    case StackType::Pose:
      return array ? "goals" : "p";
    default:
      return array ? "names" : "name";
  }
}

/// Every row of instructions.def, on its own: the assembler finds it by its mnemonic (the
/// typed variant by its slot), the verifier types it by the row, the disassembler writes it
/// back, and the engine runs it. A row the rest does not follow fails here.
TEST(Expression, EveryInstructionOfTheTableAssemblesVerifiesDisassemblesAndRuns) {
  ExpressionFixture f;
  const BlackboardSpec& bb = f.builder.blackboard();
  ASSERT_EQ(kInstructions.size(), kInstructionCount);
  for (const InstructionInfo& row : kInstructions) {
    SCOPED_TRACE(std::string(row.mnemonic));
    std::string code;
    for (const StackType t : row.pops) {
      if (t != StackType::None) code += pushOf(t) + "; ";
    }
    const std::size_t at = static_cast<std::size_t>(std::count(code.begin(), code.end(), ';'));
    code += row.mnemonic;
    switch (row.operand) {
      case Operand::None:
        break;
      case Operand::Bool:
        code += " true";
        break;
      case Operand::Int:
        code += " 3";
        break;
      case Operand::Float:
        code += " 0.5";
        break;
      case Operand::String:
        code += " \"s\"";
        break;
      case Operand::ScalarSlot:
      case Operand::ElementSlot:
      case Operand::ArraySlot:
      case Operand::ArrayPair:
        code += " " + slotFor(row.operand, row.slot);
        break;
      case Operand::Field:
        code += " yaw";
        break;
      case Operand::Jump:
        // A short circuit's jump keeps its bool, which the fall-through pushes again.
        code += row.flow == Flow::ShortCircuit ? " +2; push.b false" : " +1";
        break;
    }
    if (row.push != StackType::None || row.flow == Flow::ShortCircuit) code += "; pop";
    const Expression e = assembleExpression(code, bb);
    ASSERT_EQ(e.code.at(at).op, row.op) << code;
    EXPECT_NO_THROW(verifyExpression(e, bb, ExpressionUse::Script)) << code;
    EXPECT_EQ(assembleExpression(disassembleExpression(e, bb), bb), e) << code;
    f.script(code);
    EXPECT_EQ(f.last, S::Success) << code;
  }
}

TEST(Expression, SlotOpsTakeTheVariantOfTheSlotsType) {
  EXPECT_EQ(slotTyped(Op::LoadBool, BaseType::Duration), Op::LoadInt);
  EXPECT_EQ(slotTyped(Op::LoadFloat, BaseType::String), Op::LoadString);
  EXPECT_EQ(slotTyped(Op::StoreIndexBool, BaseType::Pose2D), Op::StoreIndexPose);
  EXPECT_EQ(slotTyped(Op::IndexBool, BaseType::Opaque), std::nullopt);
  EXPECT_EQ(slotTyped(Op::AddI, BaseType::Float), Op::AddI);  // no typed variants
  EXPECT_EQ(slotTyped(Op::LenArray, BaseType::Opaque), Op::LenArray);
}

TEST(Expression, AnOpcodeOutsideTheTableIsRefusedByName) {
  ExpressionFixture f;
  const BlackboardSpec& bb = f.builder.blackboard();
  Expression e = assembleExpression("push.b true", bb);
  e.code[0].op = static_cast<Op>(kInstructionCount + 100);
  try {
    verifyExpression(e, bb, ExpressionUse::Condition);
    ADD_FAILURE() << "accepted";
  } catch (const SpecError& error) {
    EXPECT_STREQ(error.what(), "expression instruction 0 (unknown opcode): unknown opcode");
  }
  EXPECT_THROW(disassembleExpression(e, bb), SpecError);
}

}  // namespace
}  // namespace canopy::engine
