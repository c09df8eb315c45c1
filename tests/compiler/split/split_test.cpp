// Host assignment, the split and topic naming, on small programs.

#include <gtest/gtest.h>

#include <sstream>

#include "canopy/compiler/compilation.h"
#include "canopy/compiler/emit/split_printer.h"
#include "canopy/compiler/split/host_assignment.h"
#include "canopy/compiler/split/instantiate.h"
#include "canopy/compiler/split/split_pipeline.h"

namespace canopy::split {
namespace {

constexpr const char* kFleet = R"(
import std.nav;
fleet {
  planner tpu;
  robot type Turtle { recovery = Recover; }
  robot r1, r2: Turtle;
}
tree Recover() on Turtle { BackUp(); }
tree Go(goal: Pose2D) on Turtle {
  var path: Path;
  ComputePathToPose(goal = goal, path -> path);
  FollowPath(path = path);
}
)";

struct Compiled {
  Compilation c;
  std::unique_ptr<SplitProgram> split;
};

std::unique_ptr<Compiled> compile(const std::string& body) {
  auto out = std::make_unique<Compiled>();
  out->c.parseText("t.task", std::string(kFleet) + body);
  EXPECT_TRUE(out->c.check());
  std::ostringstream diags;
  out->c.diags().printText(diags, {});
  EXPECT_FALSE(out->c.diags().hasErrors()) << diags.str();
  if (out->c.program()) {
    out->split = runSplitStages(*out->c.program(), out->c.diags(), SplitStage::Split);
  }
  return out;
}

/// The instantiated tree and its host assignment, before the split.
struct Assigned {
  Compilation c;
  SplitProgram program;
  std::unique_ptr<HostAssignment> hosts;
  std::string hostOf(const Node& n) const { return program.hosts.at(hosts->host(n)).name; }
};

std::unique_ptr<Assigned> assign(const std::string& body) {
  auto out = std::make_unique<Assigned>();
  out->c.parseText("t.task", std::string(kFleet) + body);
  EXPECT_TRUE(out->c.check());
  Instantiate(*out->c.program()).run(out->program);
  out->hosts = std::make_unique<HostAssignment>(out->program);
  return out;
}

TEST(TopicNames, SnakeCaseInThePapersStyle) {
  EXPECT_EQ(topicToken("Navigate"), "navigate");
  EXPECT_EQ(topicToken("ComputePathToPose"), "compute_path_to_pose");
  EXPECT_EQ(topicToken("ReadIMUData"), "read_imu_data");
  EXPECT_EQ(topicToken("go_home"), "go_home");
  EXPECT_EQ(topicPrefix(Host{HostKind::Robot, "r1", "Turtle"}, "navigate"), "/r1/navigate");
  EXPECT_EQ(topicPrefix(Host{HostKind::EachRobot, "each_Turtle", "Turtle"}, "spin"), "~/spin");
}

TEST(HostAssignment, RobotParametersAreBoundPerInstance) {
  auto a = assign(R"(
tree Task(r: Turtle) { r.Go(goal = Pose2D(1.0, 1.0, 0.0)); Wait(1s); }
tree main() { parallel all { Task(r = r1); Task(r = r2); } }
)");
  const Node& root = *a->program.instantiated;
  ASSERT_EQ(root.children.size(), 2u);
  EXPECT_EQ(a->hostOf(root), "tpu");
  const Node& task1 = *root.children[0];
  const Node& task2 = *root.children[1];
  EXPECT_EQ(a->hostOf(task1), "tpu");
  // Task's body: Sequence(r.Go, Wait): Go on the bound robot, Wait on the planner.
  const Node& go1 = *task1.children[0]->children[0];
  const Node& go2 = *task2.children[0]->children[0];
  ASSERT_EQ(go1.kind, IrNodeKind::Subtree);
  EXPECT_EQ(a->hostOf(go1), "r1");
  EXPECT_EQ(a->hostOf(go2), "r2");
  EXPECT_EQ(a->hostOf(*go1.children[0]->children[0]), "r1");     // ComputePathToPose
  EXPECT_EQ(a->hostOf(*task1.children[0]->children[1]), "tpu");  // Wait
}

TEST(HostAssignment, CompositeMovesOnlyWhenAllChildrenAgree) {
  auto a = assign(R"(
tree main() {
  sequence {
    fallback { r1.Spin(); r1.BackUp(); }
    fallback { r1.Spin(); r2.BackUp(); }
  }
}
)");
  const Node& root = *a->program.instantiated;
  EXPECT_EQ(a->hostOf(*root.children[0]), "r1");
  EXPECT_EQ(a->hostOf(*root.children[1]), "tpu");
  EXPECT_EQ(a->hostOf(root), "tpu");
}

TEST(HostAssignment, RecoveryRunsOnItsRobot) {
  auto a = assign("tree main() { r2.BackUp(); }\n");
  ASSERT_EQ(a->program.recoveries.size(), 3u);
  EXPECT_EQ(a->program.recoveries[0], nullptr);
  ASSERT_NE(a->program.recoveries[2], nullptr);
  EXPECT_EQ(a->hostOf(*a->program.recoveries[2]), "r2");
}

TEST(Split, SameTreeTwiceOnOneRobotGetsNumberedTopics) {
  auto c = compile(R"(
var n: int = 0;
tree main() {
  sequence {
    r1.Go(goal = Pose2D(1.0, 0.0, 0.0));
    n = n + 1;
    r1.Go(goal = Pose2D(2.0, 0.0, 0.0));
    r2.Go(goal = Pose2D(3.0, 0.0, 0.0));
  }
}
)");
  ASSERT_TRUE(c->split);
  const auto& ch = c->split->channels;
  ASSERT_EQ(ch.size(), 3u);
  EXPECT_EQ(ch[0].command_topic, "/r1/go/command");
  EXPECT_EQ(ch[1].command_topic, "/r1/go_2/command");
  EXPECT_EQ(ch[1].channel_name, "/r1/go_2");
  EXPECT_EQ(ch[1].state_topic, "/r1/go_2/state");
  EXPECT_EQ(ch[1].status_topic, "/r1/go_2/status");
  EXPECT_EQ(ch[2].command_topic, "/r2/go/command");
  ASSERT_EQ(ch[0].command.size(), 1u);
  EXPECT_EQ(ch[0].command[0].name, "goal");
  EXPECT_EQ(ch[0].command[0].type.str(), "Pose2D");
  EXPECT_TRUE(ch[0].state.empty());
}

TEST(Split, RobotRootIsFallbackOfServerAndRecovery) {
  auto c = compile("tree main() { r1.Go(goal = Pose2D(1.0, 0.0, 0.0)); }\n");
  ASSERT_TRUE(c->split);
  const Node& planner = *c->split->trees[0].root;
  EXPECT_EQ(planner.kind, IrNodeKind::ActionClient);
  const Node& robot = *c->split->trees[1].root;
  ASSERT_EQ(robot.kind, IrNodeKind::Composite);
  EXPECT_EQ(robot.composite, ast::CompositeKind::Fallback);
  ASSERT_EQ(robot.children.size(), 2u);
  EXPECT_EQ(robot.children[0]->kind, IrNodeKind::ActionServer);
  EXPECT_EQ(robot.children[1]->kind, IrNodeKind::Subtree);
  EXPECT_EQ(robot.children[1]->name, "Recover");
  EXPECT_EQ(c->split->trees[2].root, nullptr);  // r2 serves nothing
}

TEST(Split, OutsideVariablesTravelInCommandAndState) {
  auto c = compile(R"(
var target: Pose2D = Pose2D(1.0, 0.0, 0.0);
var plan: Path;
tree main() {
  sequence {
    r1.ComputePathToPose(goal = target, path -> plan);
    r1.Spin();
  }
  r1.FollowPath(path = plan);
}
)");
  ASSERT_TRUE(c->split);
  const auto& ch = c->split->channels;
  ASSERT_EQ(ch.size(), 1u);  // the whole main body runs on r1
  // `plan` is opaque and used on r1 only: it lives there and travels in no channel.
  ASSERT_EQ(ch[0].command.size(), 1u);
  EXPECT_EQ(ch[0].command[0].name, "target");
  EXPECT_TRUE(ch[0].state.empty());
}

TEST(Split, ScalarOutsideVariablesTravelInCommandAndState) {
  auto c = compile(R"(
action Measure(in target: Pose2D, out range: float) on robot;
var target: Pose2D = Pose2D(1.0, 0.0, 0.0);
var range: float = 0.0;
tree main() {
  sequence {
    r1.Measure(target = target, range -> range);
    r1.Spin();
  }
}
)");
  ASSERT_TRUE(c->split);
  const auto& ch = c->split->channels;
  ASSERT_EQ(ch.size(), 1u);
  // `range` may be written by the moved sequence: its current value goes with the goal, so a
  // run that fails before writing it gives back the caller's value, not a stale one.
  ASSERT_EQ(ch[0].command.size(), 2u);
  EXPECT_EQ(ch[0].command[0].name, "target");
  EXPECT_EQ(ch[0].command[1].name, "range");
  ASSERT_EQ(ch[0].state.size(), 1u);
  EXPECT_EQ(ch[0].state[0].name, "range");
}

TEST(Split, AnOpaqueValueUsedOnTwoHostsIsE0402) {
  Compilation c;
  c.parseText("t.task", std::string(kFleet) + R"(
var plan: Path;
tree main() {
  r1.ComputePathToPose(goal = Pose2D(1.0, 0.0, 0.0), path -> plan);
  r2.FollowPath(path = plan);
}
)");
  EXPECT_FALSE(c.check());
  std::vector<std::string> codes;
  for (const Diagnostic& d : c.diags().sorted()) codes.push_back(info(d.code).code);
  EXPECT_EQ(codes, std::vector<std::string>{"E0402"});
}

TEST(Split, OutputIsDeterministic) {
  const std::string body = "tree main() { parallel all { r1.Spin(); r2.Spin(); } }\n";
  auto a = compile(body);
  auto b = compile(body);
  ASSERT_TRUE(a->split && b->split);
  std::ostringstream sa, sb, da, db;
  printSplit(sa, *a->split, a->c.sources());
  printSplit(sb, *b->split, b->c.sources());
  printDot(da, *a->split);
  printDot(db, *b->split);
  EXPECT_EQ(sa.str(), sb.str());
  EXPECT_EQ(da.str(), db.str());
  EXPECT_NE(da.str().find("subgraph cluster_r1"), std::string::npos);
  EXPECT_NE(da.str().find("label=\"/r2/spin\""), std::string::npos);
}

TEST(Split, TheGraphByTypeDrawsARobotTypesTreeOnceWithOneLabelledEdgePerChannel) {
  auto c = compile("tree main() { parallel all { r1.Spin(); r2.Spin(); } }\n");
  ASSERT_TRUE(c->split);
  std::ostringstream by_type, per_host;
  printDot(by_type, *c->split, DotLayout::ByType);
  printDot(per_host, *c->split, DotLayout::PerHost);
  const std::string g = by_type.str();
  const auto count = [](const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1))
      ++n;
    return n;
  };
  EXPECT_EQ(count(g, "subgraph cluster_"), 2u) << g;  // the planner, and r1 and r2 once
  EXPECT_NE(g.find("label=\"r1, r2 — Turtle (robot Turtle"), std::string::npos) << g;
  EXPECT_EQ(count(g, "style=dashed, arrowhead=normal"), 2u) << g;  // both clients still point
  EXPECT_EQ(count(g, "label=\"/{r1,r2}/spin\""), 1u) << g;         // one label for the type
  EXPECT_NE(g.find("ActionServer <- ~/spin"), std::string::npos) << g;
  EXPECT_EQ(count(per_host.str(), "subgraph cluster_"), 3u);
  // A robot whose tree differs is drawn on its own.
  auto d = compile("tree main() { parallel all { r1.Spin(); r2.Wait(1s); } }\n");
  ASSERT_TRUE(d->split);
  std::ostringstream mixed;
  printDot(mixed, *d->split, DotLayout::ByType);
  EXPECT_EQ(count(mixed.str(), "subgraph cluster_"), 3u) << mixed.str();
}

}  // namespace
}  // namespace canopy::split
