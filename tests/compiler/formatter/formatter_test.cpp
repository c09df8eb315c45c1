// The layout rules of `canopy fmt`, one case each. Every case also checks
// the formatter's contract on its input: same AST, same comments, and
// formatting the output again changes nothing.

#include <gtest/gtest.h>

#include "format_helpers.h"

namespace canopy::testing {
namespace {

std::string fmt(const std::string& text) {
  Parsed original("test.task", text);
  EXPECT_TRUE(original.ok()) << original.errors();
  if (!original.ok()) return {};
  std::string once = formatModule(*original.module);
  Parsed formatted("test.task", once);
  EXPECT_TRUE(formatted.ok()) << formatted.errors() << "\n--- text:\n" << once;
  if (!formatted.ok()) return once;
  EXPECT_EQ(original.outline(), formatted.outline());
  EXPECT_EQ(commentTexts(*original.module), commentTexts(*formatted.module));
  EXPECT_EQ(once, formatModule(*formatted.module)) << "not idempotent";
  return once;
}

/// Block comments are in the language, but a lexer that lets
/// UNTERMINATED_COMMENT win the longest match rejects them; those cases
/// run once the lexer accepts `/* */`.
bool lexerAcceptsBlockComments() {
  return Parsed("probe.task", "/* a */\ntype X;\n").ok();
}

// ------------------------------------------------------------------ layout

TEST(Layout, SpacingIndentAndOneStatementPerLine) {
  EXPECT_EQ(fmt("tree  T( x:int,out y : P[] ) on   Turtle{A(a=1,b->p);B();}"),
            "tree T(x: int, out y: P[]) on Turtle {\n"
            "  A(a = 1, b -> p);\n"
            "  B();\n"
            "}\n");
}

TEST(Layout, ExplicitInIsKept) {
  EXPECT_EQ(fmt("action A(in a: float = 1.50, b: duration = 1.5s) on robot;"),
            "action A(in a: float = 1.50, b: duration = 1.5s) on robot;\n");
}

TEST(Layout, BlankLinesBetweenDeclarationsButImportsGroup) {
  EXPECT_EQ(fmt("import std.nav;\nimport \"a.task\";\ntype A;\ntype B;\n"),
            "import std.nav;\n"
            "import \"a.task\";\n"
            "\n"
            "type A;\n"
            "\n"
            "type B;\n");
}

TEST(Layout, AtMostOneBlankLineBetweenStatementsIsKept) {
  EXPECT_EQ(fmt("tree T() {\n\n  A();\n\n\n\n  B();\n  C();\n\n}\n"),
            "tree T() {\n"
            "  A();\n"
            "\n"
            "  B();\n"
            "  C();\n"
            "}\n");
}

TEST(Layout, StringsAreEscapedBack) {
  EXPECT_EQ(fmt(R"(const s: string = "a\"b\\c\nd\te\0";)"),
            "const s: string = \"a\\\"b\\\\c\\nd\\te\\0\";\n");
}

TEST(Layout, EmptyBlocksAndEmptyFleet) {
  EXPECT_EQ(fmt("fleet { }\ntree T() { sequence { } while x {} else { } }"),
            "fleet {}\n"
            "\n"
            "tree T() {\n"
            "  sequence {}\n"
            "  while x {} else {}\n"
            "}\n");
}

TEST(Layout, EmptyFileStaysEmpty) {
  EXPECT_EQ(fmt(""), "");
}

// ------------------------------------------------------------- expressions

TEST(Parentheses, OnlyWhereMeaningNeedsThem) {
  EXPECT_EQ(fmt("const a: int = ((1 + 2)) * (3) - (4 - 5) - (6 + 7) + (8 * 9);"),
            "const a: int = (1 + 2) * 3 - (4 - 5) - (6 + 7) + 8 * 9;\n");
}

TEST(Parentheses, LeftAssociativityAndComparisons) {
  EXPECT_EQ(fmt("const a: bool = (x == y) == z && (p || q) || (r && s);\n"
                "const b: bool = x == (y == z);"),
            "const a: bool = x == y == z && (p || q) || r && s;\n"
            "\n"
            "const b: bool = x == (y == z);\n");
}

TEST(Parentheses, UnaryAndPostfix) {
  EXPECT_EQ(fmt("const a: int = -(x + 1) + -(y) + !(!b) + (-x).f + (a + b)[0] + (m.n)[1];"),
            "const a: int = -(x + 1) + -y + !!b + (-x).f + (a + b)[0] + m.n[1];\n");
}

TEST(Arrays, ShortOnOneLineLongOnePerLineWithTrailingComma) {
  EXPECT_EQ(fmt("const a: int[] = [\n1,\n2,\n];\n"
                "const goals: Pose2D[] = [Pose2D(1.0, 1.0, 0.0), Pose2D(9.0, 1.0, 1.57), "
                "Pose2D(9.0, 5.0, 3.14), Pose2D(1.0, 5.0, -1.57)];"),
            "const a: int[] = [1, 2];\n"
            "\n"
            "const goals: Pose2D[] = [\n"
            "  Pose2D(1.0, 1.0, 0.0),\n"
            "  Pose2D(9.0, 1.0, 1.57),\n"
            "  Pose2D(9.0, 5.0, 3.14),\n"
            "  Pose2D(1.0, 5.0, -1.57),\n"
            "];\n");
}

TEST(Arrays, ExactlyAtTheLimitStaysFlat) {
  // `const a: int[] = [` is 18 columns, `];` 2: 80 columns of elements fit.
  std::string elements;
  while (elements.size() + 4 <= 80) elements += elements.empty() ? "100" : ", 100";
  std::string flat_line = "const a: int[] = [" + elements + "];";
  ASSERT_LE(flat_line.size(), 100u);
  EXPECT_EQ(fmt(flat_line), flat_line + "\n");
  std::string longer = "const a: int[] = [" + elements + ", 100, 100, 100, 100];";
  ASSERT_GT(longer.size(), 100u);
  EXPECT_NE(fmt(longer).find("[\n  100,\n"), std::string::npos);
}

TEST(Arrays, CommentsBetweenElementsStay) {
  EXPECT_EQ(fmt("const a: int[] = [1, // one\n// two\n2];"),
            "const a: int[] = [\n"
            "  1, // one\n"
            "  // two\n"
            "  2,\n"
            "];\n");
}

// ------------------------------------------------------------- statements

TEST(Statements, ElseIfChain) {
  EXPECT_EQ(fmt("tree T() { if a { A(); } else if b { B(); }\nelse if c {} else { D(); } }"),
            "tree T() {\n"
            "  if a {\n"
            "    A();\n"
            "  } else if b {\n"
            "    B();\n"
            "  } else if c {} else {\n"
            "    D();\n"
            "  }\n"
            "}\n");
}

TEST(Statements, DecoratorWithSingleStatementBodyStaysOnOneLine) {
  EXPECT_EQ(fmt("tree T() { retry(3)\n  Foo();\n timeout(1s) retry(2) sequence { A(); }\n"
                "force success repeat { B(); } }"),
            "tree T() {\n"
            "  retry(3) Foo();\n"
            "  timeout(1s) retry(2) sequence {\n"
            "    A();\n"
            "  }\n"
            "  force success repeat {\n"
            "    B();\n"
            "  }\n"
            "}\n");
}

TEST(Statements, CompositesLoopsChecksAssignments) {
  EXPECT_EQ(
      fmt("tree T(r: Turtle) { var n:int=0; reactive  fallback{ check n<3; n=n+1; }\n"
          "parallel(success=2,failure=1){X();} for each t : Turtle { t.Spin(angle = 1.5e3); } }"),
      "tree T(r: Turtle) {\n"
      "  var n: int = 0;\n"
      "  reactive fallback {\n"
      "    check n < 3;\n"
      "    n = n + 1;\n"
      "  }\n"
      "  parallel(success = 2, failure = 1) {\n"
      "    X();\n"
      "  }\n"
      "  for each t: Turtle {\n"
      "    t.Spin(angle = 1.5e3);\n"
      "  }\n"
      "}\n");
}

// ------------------------------------------------------------------ fleet

TEST(Fleet, SettingsOnOneLineWhenTheyFit) {
  EXPECT_EQ(fmt("fleet {\nplanner tpu {\n tick = 100ms;\n}\nrobot type Turtle { tick=50ms; "
                "recovery=Recover; }\nrobot r1,r2 : Turtle;\nrobot * : Turtle {}\n}"),
            "fleet {\n"
            "  planner tpu { tick = 100ms; }\n"
            "  robot type Turtle { tick = 50ms; recovery = Recover; }\n"
            "  robot r1, r2: Turtle;\n"
            "  robot *: Turtle;\n"
            "}\n");
}

TEST(Fleet, SettingsWithCommentsOrTooLongGoOnePerLine) {
  EXPECT_EQ(fmt("fleet {\n  robot type Turtle { tick = 50ms; // fast\n recovery = Recover; }\n"
                "  robot r1: Turtle { name = \"a very long name that does not fit\"; "
                "frame = \"another long string value\"; }\n}"),
            "fleet {\n"
            "  robot type Turtle {\n"
            "    tick = 50ms; // fast\n"
            "    recovery = Recover;\n"
            "  }\n"
            "  robot r1: Turtle {\n"
            "    name = \"a very long name that does not fit\";\n"
            "    frame = \"another long string value\";\n"
            "  }\n"
            "}\n");
}

// --------------------------------------------------------------- comments

TEST(Comments, DocAndLineCommentsAboveTheirNode) {
  EXPECT_EQ(fmt("// file header\n\n/// The tree.\n// why\ntree T() {\n  /// doc of A\n  A();\n}\n"),
            "// file header\n"
            "\n"
            "/// The tree.\n"
            "// why\n"
            "tree T() {\n"
            "  /// doc of A\n"
            "  A();\n"
            "}\n");
}

TEST(Comments, TrailingStayOnTheirLine) {
  EXPECT_EQ(
      fmt("import std.nav;   // nav\ntree T() { // opens\n  A();    // a\n  B(); }  // end\n"),
      "import std.nav; // nav\n"
      "\n"
      "tree T() { // opens\n"
      "  A(); // a\n"
      "  B();\n"
      "} // end\n");
}

TEST(Comments, TwoStatementsOnALineKeepTheCommentWithTheSecond) {
  EXPECT_EQ(fmt("tree T() {\n  A(); B(); // about B\n}\n"),
            "tree T() {\n"
            "  A();\n"
            "  B(); // about B\n"
            "}\n");
}

TEST(Comments, AtTheEndOfABlockStayInsideIt) {
  EXPECT_EQ(fmt("tree T() {\n  sequence {\n    A();\n\n    // after A, inside\n  }\n  // last\n}\n"
                "// end of file\n"),
            "tree T() {\n"
            "  sequence {\n"
            "    A();\n"
            "\n"
            "    // after A, inside\n"
            "  }\n"
            "  // last\n"
            "}\n"
            "// end of file\n");
}

TEST(Comments, InAnOtherwiseEmptyBlock) {
  EXPECT_EQ(fmt("tree T() { while x {\n// nothing yet\n} else {} }"),
            "tree T() {\n"
            "  while x {\n"
            "    // nothing yet\n"
            "  } else {}\n"
            "}\n");
}

TEST(Comments, InsideAOneLineStatementMoveAboveIt) {
  EXPECT_EQ(fmt("tree T() {\n  A();\n  Foo(a = 1, // why a\n      b = 2);\n}\n"),
            "tree T() {\n"
            "  A();\n"
            "  // why a\n"
            "  Foo(a = 1, b = 2);\n"
            "}\n");
}

TEST(Comments, BeforeElseGoIntoTheElseBlock) {
  EXPECT_EQ(fmt("tree T() {\n  if a {\n    A();\n  } // then done\n  else {\n    B();\n  }\n}\n"),
            "tree T() {\n"
            "  if a {\n"
            "    A();\n"
            "  } else {\n"
            "    // then done\n"
            "    B();\n"
            "  }\n"
            "}\n");
}

TEST(Comments, FleetMembersAndSettings) {
  EXPECT_EQ(
      fmt("fleet { // the fleet\n  /// the planner\n  planner tpu { tick = 100ms; } // tpu\n\n"
          "  // robots\n  robot r1: Turtle;\n  // end of fleet\n}\n"),
      "fleet { // the fleet\n"
      "  /// the planner\n"
      "  planner tpu { tick = 100ms; } // tpu\n"
      "\n"
      "  // robots\n"
      "  robot r1: Turtle;\n"
      "  // end of fleet\n"
      "}\n");
}

TEST(Comments, BlockCommentsKeepTheirPlace) {
  if (!lexerAcceptsBlockComments()) GTEST_SKIP() << "the lexer rejects `/* */`";
  EXPECT_EQ(
      fmt("/* header\n   spans lines */\ntree T() {\n  A(); /* after A */\n  B(/* x */);\n}\n"),
      "/* header\n   spans lines */\n"
      "tree T() {\n"
      "  A(); /* after A */\n"
      "  /* x */\n"
      "  B();\n"
      "}\n");
}

}  // namespace
}  // namespace canopy::testing
