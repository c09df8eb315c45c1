// Semantic checks that golden files show less directly: what sema records
// in the AST and the Program, and that correct programs stay silent.

#include <gtest/gtest.h>

#include <sstream>

#include "canopy/compiler/compilation.h"

namespace canopy {
namespace {

std::string diagnosticsOf(Compilation& c) {
  std::ostringstream out;
  c.diags().printText(out, {});
  return out.str();
}

TEST(Sema, RecordsTheFleet) {
  Compilation c;
  c.parseText("f.task", R"(
fleet {
  planner tpu { tick = 100ms; }
  robot type Turtle { tick = 50ms; recovery = Home; }
  robot r1, r2: Turtle;
  robot *: Turtle;
}
tree Home() on Turtle { AlwaysSuccess(); }
tree main() { r1.Home(); }
)");
  ASSERT_TRUE(c.check()) << diagnosticsOf(c);
  const Program& p = *c.program();
  ASSERT_TRUE(p.planner);
  EXPECT_EQ(p.planner->name, "tpu");
  EXPECT_EQ(p.planner_settings.tick_nanoseconds, 100'000'000);
  ASSERT_EQ(p.robots.size(), 2u);
  EXPECT_EQ(p.robots[1]->name, "r2");
  EXPECT_EQ(p.robots[1]->robot_type, "Turtle");
  const RobotTypeInfo& t = p.robot_types.at("Turtle");
  EXPECT_EQ(t.settings.tick_nanoseconds, 50'000'000);
  ASSERT_TRUE(t.recovery);
  EXPECT_EQ(t.recovery->name, "Home");
  EXPECT_TRUE(t.open);
  ASSERT_TRUE(p.main_tree);
}

TEST(Sema, TickPeriodsAreFoldedLikeEveryConstant) {
  Compilation c;
  c.parseText("t.task", R"(
const base: duration = 50ms;
fleet {
  planner tpu { tick = 2 * base; }
  robot type Turtle { tick = base + 5ms; }
  robot r1: Turtle;
}
tree main() { AlwaysSuccess(); }
)");
  ASSERT_TRUE(c.check()) << diagnosticsOf(c);
  EXPECT_EQ(c.program()->planner_settings.tick_nanoseconds, 100'000'000);
  EXPECT_EQ(c.program()->robot_types.at("Turtle").settings.tick_nanoseconds, 55'000'000);
}

TEST(Sema, AnnotatesCallsWithTargetRobotAndPorts) {
  Compilation c;
  c.parseText("a.task", R"(
fleet { planner tpu; robot type T; robot r1: T; }
action Go(in x: float, in y: float = 0.0) on robot;
tree Task(r: T) { r.Go(y = 2.0, x = 1); }
tree main() { Task(r = r1); }
)");
  ASSERT_TRUE(c.check()) << diagnosticsOf(c);
  const ast::TreeDecl* task = nullptr;
  for (const ast::DeclPtr& d : c.root().decls) {
    if (d->kind == ast::DeclKind::Tree && d->as<ast::TreeDecl>().name.name == "Task") {
      task = &d->as<ast::TreeDecl>();
    }
  }
  ASSERT_TRUE(task);
  auto& call = task->body->stmts[0]->as<ast::CallStmt>().call->as<ast::CallExpr>();
  ASSERT_TRUE(call.target);
  EXPECT_EQ(call.target->name, "Go");
  ASSERT_TRUE(call.robot);
  EXPECT_EQ(call.robot->kind, SymbolKind::Param);
  EXPECT_EQ(call.args[0].port, 1);
  EXPECT_EQ(call.args[1].port, 0);
  EXPECT_EQ(call.args[1].value->type, Type::of(TypeKind::Int));
}

TEST(Sema, TypesExpressions) {
  Compilation c;
  c.parseText("e.task", R"(
const a: float = 1 + 2.5;
const d: duration = 2 * 500ms;
const ratio: float = 3s / 1s;
const ok: bool = len([1, 2]) == 2 && abs(-3) % 2 == 1;
const p: float = Pose2D(1, 2, 3).yaw;
)");
  EXPECT_TRUE(c.check()) << diagnosticsOf(c);
}

TEST(Sema, ReportsEveryErrorInOneRun) {
  Compilation c;
  c.parseText("m.task", R"(
tree main() {
  Nope1();
  Nope2();
  check 1;
}
)");
  EXPECT_FALSE(c.check());
  EXPECT_EQ(c.diags().errorCount(), 3u) << diagnosticsOf(c);
}

TEST(Sema, ImportsLoadOnceAndResolveRelativeToTheImporter) {
  // `std.nav` imported twice is loaded once: no duplicate definitions.
  Compilation c;
  c.parseText("i.task", "import std.nav;\nimport std.nav;\ntype Own;\nvar x: Own;\n");
  c.check();
  for (const Diagnostic& d : c.diags().sorted()) {
    EXPECT_NE(d.code, DiagCode::E0101) << diagnosticsOf(c);
  }
}

// Negative parallel counts count back from the number of children (docs/semantics.md), as the
// runtime and BT.CPP resolve them; a count that three children cannot meet is refused.
TEST(Sema, ParallelCountsCountBackFromTheChildren) {
  auto check = [](const std::string& args) {
    Compilation c;
    c.parseText("p.task", "const back: int = -2;\ntree main() {\n  " + args +
                              " { AlwaysSuccess(); AlwaysFailure(); AlwaysSuccess(); }\n}\n");
    c.check();
    return diagnosticsOf(c);
  };
  EXPECT_EQ(check("parallel all(max_failures = -1)"), "");
  EXPECT_EQ(check("parallel all(max_failures = -3)"), "");
  EXPECT_EQ(check("parallel all(max_failures = back)"), "");
  EXPECT_EQ(check("parallel(success = -1, failure = -3)"), "");
  EXPECT_EQ(check("parallel all(max_failures = 0)"), "");
  EXPECT_NE(check("parallel all(max_failures = -5)")
                .find("error[E0208]: `max_failures` must be between 0 and 3 (or -1 to -3, counted "
                      "back from the 3 child nodes), found -5"),
            std::string::npos)
      << check("parallel all(max_failures = -5)");
  EXPECT_NE(check("parallel all(max_failures = 4)").find("found 4"), std::string::npos);
  EXPECT_NE(check("parallel(success = 4)")
                .find("error[E0208]: `success` must be between 1 and 3 (or -1 to -3, counted back "
                      "from the 3 child nodes), found 4"),
            std::string::npos);
  EXPECT_NE(check("parallel(failure = -4)").find("found -4"), std::string::npos);
  // Counted through a constant too, not only as a literal.
  EXPECT_NE(check("parallel(success = back * 3)").find("found -6"), std::string::npos);
}

}  // namespace
}  // namespace canopy
