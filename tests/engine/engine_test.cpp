#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <map>

#include "canopy/engine/robot_directory.h"
#include "canopy/engine/transition_log.h"
#include "canopy/engine/tree.h"
#include "canopy/engine/tree_view.h"
#include "canopy/transport/in_process.h"
#include "test_support.h"

namespace canopy::engine {

using namespace canopy::format;
namespace {

using namespace std::chrono_literals;
using S = NodeStatus;

TEST(Engine, SequenceResumesAtTheRunningChildWithoutReTickingEarlierOnes) {
  EngineFixture f;
  TreeBuilder b;
  b.sequence("root")
      .user("a", "ScriptedSyncAction", {{"script", "\"S\""}})
      .user("b", "ScriptedAction", {{"script", "\"RRS\""}})
      .end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Success);
  EXPECT_EQ(countersOf(*tree, "root/a").ticks, 1);
  EXPECT_EQ(countersOf(*tree, "root/b").ticks, 3);
  EXPECT_EQ(statusOf(*tree, "root/a"), S::Idle);
  EXPECT_EQ(statusOf(*tree, "root/b"), S::Idle);
}

TEST(Engine, SequenceFailureResetsAndRestartsFromTheFirstChild) {
  EngineFixture f;
  TreeBuilder b;
  b.sequence("root")
      .user("a", "ScriptedSyncAction", {{"script", "\"S\""}})
      .user("b", "ScriptedSyncAction", {{"script", "\"FS\""}})
      .end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Failure);
  EXPECT_EQ(tree->tickOnce(), S::Success);
  EXPECT_EQ(countersOf(*tree, "root/a").ticks, 2);
}

TEST(Engine, SequenceWithMemoryRetriesTheFailedChildOnly) {
  EngineFixture f;
  TreeBuilder b;
  b.sequenceWithMemory("root")
      .user("a", "ScriptedSyncAction", {{"script", "\"S\""}})
      .user("b", "ScriptedSyncAction", {{"script", "\"FS\""}})
      .end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Failure);
  EXPECT_EQ(tree->tickOnce(), S::Success);
  EXPECT_EQ(countersOf(*tree, "root/a").ticks, 1);
  EXPECT_EQ(countersOf(*tree, "root/b").ticks, 2);
}

TEST(Engine, ReactiveSequenceHaltsTheActionWhenTheConditionTurnsFalse) {
  EngineFixture f;
  TreeBuilder b;
  b.reactiveSequence("root")
      .user("ok", "ScriptedCondition", {{"script", "\"SSF\""}})
      .user("act", "ScriptedAction", {{"script", "\"R\""}})
      .end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(statusOf(*tree, "root/act"), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Failure);
  EXPECT_EQ(statusOf(*tree, "root/act"), S::Idle);
  EXPECT_EQ(countersOf(*tree, "root/act").halts, 1);
  EXPECT_EQ(countersOf(*tree, "root/act").ticks, 2);
}

TEST(Engine, ReactiveFallbackHaltsTheActionWhenAnEarlierConditionSucceeds) {
  EngineFixture f;
  TreeBuilder b;
  b.reactiveFallback("root")
      .user("done", "ScriptedCondition", {{"script", "\"FFS\""}})
      .user("act", "ScriptedAction", {{"script", "\"R\""}})
      .end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Success);
  EXPECT_EQ(countersOf(*tree, "root/act").halts, 1);
}

TEST(Engine, ParallelSucceedsAtTheThresholdAndHaltsTheRest) {
  EngineFixture f;
  TreeBuilder b;
  b.parallel("root", 2, 1)
      .user("a", "ScriptedAction", {{"script", "\"RS\""}})
      .user("b", "ScriptedAction", {{"script", "\"RRS\""}})
      .user("c", "ScriptedAction", {{"script", "\"R\""}})
      .end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(statusOf(*tree, "root/a"), S::Success);  // completed children are not re-ticked
  EXPECT_EQ(tree->tickOnce(), S::Success);
  EXPECT_EQ(countersOf(*tree, "root/a").ticks, 2);
  EXPECT_EQ(countersOf(*tree, "root/c").halts, 1);
  EXPECT_EQ(statusOf(*tree, "root/c"), S::Idle);
}

TEST(Engine, ParallelNegativeThresholdsCountFromTheChildren) {
  EngineFixture f;
  TreeBuilder b;
  b.parallel("root", -1, -1)  // all must succeed; fails only if all fail
      .user("a", "ScriptedAction", {{"script", "\"F\""}})
      .user("b", "ScriptedAction", {{"script", "\"RS\""}})
      .end();
  auto tree = f.make(b);
  // One failure makes success impossible at once (2 - 1 < 2).
  EXPECT_EQ(tree->tickOnce(), S::Failure);
  EXPECT_EQ(countersOf(*tree, "root/b").halts, 0);
  EXPECT_EQ(countersOf(*tree, "root/b").ticks, 0);
}

TEST(Engine, ParallelAllRunsEveryChildToCompletion) {
  EngineFixture f;
  TreeBuilder b;
  b.parallelAll("root", 2)
      .user("a", "ScriptedAction", {{"script", "\"F\""}})
      .user("b", "ScriptedAction", {{"script", "\"RRS\""}})
      .end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Success);  // one failure < max_failures 2
  EXPECT_EQ(countersOf(*tree, "root/a").ticks, 1);
}

TEST(Engine, RetryTicksAFailingSynchronousChildRepeatedlyWithinOneTick) {
  EngineFixture f;
  TreeBuilder b;
  b.retry("root", 3).user("a", "ScriptedSyncAction", {{"script", "\"F\""}});
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Failure);
  EXPECT_EQ(countersOf(*tree, "root/a").ticks, 3);
}

TEST(Engine, RepeatCountsAnAsynchronousChildAcrossTicks) {
  EngineFixture f;
  TreeBuilder b;
  b.repeat("root", 2).user("a", "ScriptedAction", {{"script", "\"RS\""}});
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Running);  // first cycle done, the second starts at once
  EXPECT_EQ(countersOf(*tree, "root/a").starts, 2);
  EXPECT_EQ(tree->tickOnce(), S::Success);
}

TEST(Engine, RepeatForeverYieldsAfterEachCycle) {
  EngineFixture f;
  TreeBuilder b;
  b.repeat("root", -1).user("a", "ScriptedSyncAction", {{"script", "\"S\""}});
  auto tree = f.make(b);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(countersOf(*tree, "root/a").ticks, 5);
}

TEST(Engine, TimeoutHaltsAnOverrunningChildAndFails) {
  EngineFixture f;
  TreeBuilder b;
  b.timeout("root", 100ms).user("a", "ScriptedAction", {{"script", "\"R\""}});
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->nextDeadline(), 100ms);
  f.clock.advance(99ms);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  f.clock.advance(1ms);
  EXPECT_EQ(tree->tickOnce(), S::Failure);
  EXPECT_EQ(countersOf(*tree, "root/a").halts, 1);
  EXPECT_EQ(countersOf(*tree, "root/a").ticks, 2);
}

TEST(Engine, DelayWaitsBeforeTheChildStarts) {
  EngineFixture f;
  TreeBuilder b;
  b.delay("root", 50ms).user("a", "ScriptedAction", {{"script", "\"S\""}});
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  f.clock.advance(49ms);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(countersOf(*tree, "root/a").ticks, 0);
  f.clock.advance(1ms);
  EXPECT_EQ(tree->tickOnce(), S::Success);
  EXPECT_EQ(countersOf(*tree, "root/a").ticks, 1);
}

TEST(Engine, SleepRunsForItsDuration) {
  EngineFixture f;
  TreeBuilder b;
  b.sleep("root", 20ms);
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  f.clock.advance(20ms);
  EXPECT_EQ(tree->tickOnce(), S::Success);
}

TEST(Engine, RunOnceRunsItsChildOnlyOnce) {
  EngineFixture f;
  TreeBuilder b;
  b.runOnce("root").user("a", "ScriptedAction", {{"script", "\"RF\""}});
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Failure);
  EXPECT_EQ(tree->tickOnce(), S::Skipped);
  EXPECT_EQ(countersOf(*tree, "root/a").ticks, 2);
}

TEST(Engine, RunOnceWithoutSkipRepeatsTheFirstResult) {
  EngineFixture f;
  TreeBuilder b;
  b.runOnce("root", false).user("a", "ScriptedSyncAction", {{"script", "\"FS\""}});
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Failure);
  EXPECT_EQ(tree->tickOnce(), S::Failure);
}

TEST(Engine, KeepRunningUntilFailure) {
  EngineFixture f;
  TreeBuilder b;
  b.keepRunningUntilFailure("root").user("a", "ScriptedSyncAction", {{"script", "\"SSF\""}});
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Failure);
}

TEST(Engine, RecoveryRetriesTheFirstChildAfterASuccessfulRecovery) {
  EngineFixture f;
  TreeBuilder b;
  b.recovery("root", 2)
      .user("work", "ScriptedSyncAction", {{"script", "\"FFS\""}})
      .user("fix", "ScriptedSyncAction", {{"script", "\"S\""}})
      .end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Success);
  EXPECT_EQ(countersOf(*tree, "root/work").ticks, 3);
  EXPECT_EQ(countersOf(*tree, "root/fix").ticks, 2);
}

TEST(Engine, RecoveryGivesUpAfterItsRetries) {
  EngineFixture f;
  TreeBuilder b;
  b.recovery("root", 1)
      .user("work", "ScriptedSyncAction", {{"script", "\"F\""}})
      .user("fix", "ScriptedSyncAction", {{"script", "\"S\""}})
      .end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Failure);
  EXPECT_EQ(countersOf(*tree, "root/work").ticks, 2);
  EXPECT_EQ(countersOf(*tree, "root/fix").ticks, 1);
}

TEST(Engine, RoundRobinResumesAtTheChildAfterTheLastSuccess) {
  EngineFixture f;
  TreeBuilder b;
  b.roundRobin("root")
      .user("a", "ScriptedSyncAction", {{"script", "\"S\""}})
      .user("b", "ScriptedSyncAction", {{"script", "\"FS\""}})
      .user("c", "ScriptedSyncAction", {{"script", "\"S\""}})
      .end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Success);  // a
  EXPECT_EQ(tree->tickOnce(), S::Success);  // b fails, c succeeds
  EXPECT_EQ(tree->tickOnce(), S::Success);  // a again
  EXPECT_EQ(countersOf(*tree, "root/a").ticks, 2);
  EXPECT_EQ(countersOf(*tree, "root/b").ticks, 1);
  EXPECT_EQ(countersOf(*tree, "root/c").ticks, 1);
}

TEST(Engine, PipelineSequenceReticksAFinishedStatefulChildWithoutRestartingIt) {
  // BT.CPP's StatefulActionNode keeps SUCCESS until its parent resets it: re-ticked, it returns
  // SUCCESS without onStart(). A sync action is called again on every re-tick.
  EngineFixture f;
  TreeBuilder b;
  b.pipelineSequence("root")
      .user("rate", "ScriptedAction", {{"script", "\"SR\""}})
      .user("check", "ScriptedSyncAction", {{"script", "\"S\""}})
      .user("follow", "ScriptedAction", {{"script", "\"RRS\""}})
      .end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(statusOf(*tree, "root/rate"), S::Success);
  EXPECT_EQ(tree->tickOnce(), S::Success);
  EXPECT_EQ(countersOf(*tree, "root/rate").starts, 1);
  EXPECT_EQ(countersOf(*tree, "root/rate").ticks, 1);
  EXPECT_EQ(countersOf(*tree, "root/rate").halts, 0);
  EXPECT_EQ(countersOf(*tree, "root/check").ticks, 3);
  EXPECT_EQ(statusOf(*tree, "root/rate"), S::Idle) << "the pipeline's end resets it";
  // The next run starts it again.
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(countersOf(*tree, "root/rate").starts, 2);
}

TEST(Engine, AFinishedStatefulRootStartsAgainOnTheNextTick) {
  EngineFixture f;
  TreeBuilder b;
  b.user("root", "ScriptedAction", {{"script", "\"RS\""}});
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Success);
  EXPECT_EQ(tree->status(), S::Success) << "the root keeps its final status";
  EXPECT_EQ(tree->tickOnce(), S::Running) << "a new run: onStart() again";
  EXPECT_EQ(countersOf(*tree, "root").starts, 2);
  TreeBuilder s;
  s.sleep("root", 100ms);
  auto sleeper = f.make(s);
  EXPECT_EQ(sleeper->tickOnce(), S::Running);
  f.clock.advance(100ms);
  EXPECT_EQ(sleeper->tickOnce(), S::Success);
  EXPECT_EQ(sleeper->tickOnce(), S::Running) << "Sleep at the root sleeps again";
}

TEST(Engine, AScriptedNodeWithAnEmptyScriptFailsWhenTickedAndIsReported) {
  // The tree fuzzer's heap-buffer-overflow (tests/fuzz/regressions/empty-script.tree): the
  // script may arrive later through a slot, so loading accepts it; a tick must not index it.
  for (const char* type : {"ScriptedSyncAction", "ScriptedCondition", "ScriptedAction"}) {
    EngineFixture f;
    TreeBuilder b;
    b.retry("root", 6).user("a", type, {{"script", "\"\""}});
    auto tree = f.make(b);
    EXPECT_EQ(tree->tickOnce(), S::Failure) << type;
    EXPECT_EQ(countersOf(*tree, "root/a").ticks, 0) << type;
    ASSERT_EQ(f.diagnostics.size(), 1u) << type;
    EXPECT_NE(f.diagnostics[0].message.find("empty script"), std::string::npos)
        << f.diagnostics[0].message;
  }
}

TEST(Engine, IfThenElseKeepsTheChosenBranchWhileItRuns) {
  EngineFixture f;
  TreeBuilder b;
  b.ifThenElse("root")
      .user("cond", "ScriptedCondition", {{"script", "\"FS\""}})
      .user("then", "ScriptedAction", {{"script", "\"S\""}})
      .user("else", "ScriptedAction", {{"script", "\"RS\""}})
      .end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Success);
  EXPECT_EQ(countersOf(*tree, "root/cond").ticks, 1);
  EXPECT_EQ(countersOf(*tree, "root/then").ticks, 0);
}

TEST(Engine, WhileDoElseHaltsTheOtherBranchWhenTheConditionChanges) {
  EngineFixture f;
  TreeBuilder b;
  b.whileDoElse("root")
      .user("cond", "ScriptedCondition", {{"script", "\"SF\""}})
      .user("do", "ScriptedAction", {{"script", "\"R\""}})
      .user("else", "ScriptedAction", {{"script", "\"R\""}})
      .end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(countersOf(*tree, "root/do").halts, 1);
  EXPECT_EQ(statusOf(*tree, "root/else"), S::Running);
}

TEST(Engine, RateControllerStartsTheChildAtMostOncePerPeriod) {
  EngineFixture f;
  TreeBuilder b;
  b.rateController("root", 100ms).user("a", "ScriptedSyncAction", {{"script", "\"S\""}});
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Success);
  // The root is not reset by a parent, so the next tick within the period is throttled.
  f.clock.advance(50ms);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(countersOf(*tree, "root/a").ticks, 1);
  f.clock.advance(50ms);
  EXPECT_EQ(tree->tickOnce(), S::Success);
  EXPECT_EQ(countersOf(*tree, "root/a").ticks, 2);
}

TEST(Engine, InverterAndForceDecorators) {
  EngineFixture f;
  TreeBuilder b;
  b.sequence("root")
      .inverter("not")
      .alwaysFailure("f")
      .forceSuccess("fs")
      .alwaysFailure("f")
      .forceFailure("ff")
      .alwaysSuccess("s")
      .end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Failure);
  EXPECT_EQ(tree->find("root/ff/s"), 6);
}

TEST(Engine, HaltingTheTreeRunsTheHaltHooksOfRunningNodes) {
  EngineFixture f;
  TreeBuilder b;
  b.parallel("root", -1, 1)
      .user("a", "ScriptedAction", {{"script", "\"R\""}})
      .sequence("s")
      .alwaysSuccess("ok")
      .user("b", "ScriptedAction", {{"script", "\"R\""}})
      .end()
      .end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  tree->halt();
  EXPECT_EQ(tree->status(), S::Idle);
  EXPECT_EQ(countersOf(*tree, "root/a").halts, 1);
  EXPECT_EQ(countersOf(*tree, "root/s/b").halts, 1);
  for (std::uint32_t i = 0; i < tree->size(); ++i) EXPECT_EQ(tree->status(i), S::Idle);
}

class ReturnsIdle final : public SyncActionNode {
 public:
  static PortList providedPorts() { return {}; }
  explicit ReturnsIdle(const NodeContext&) {}
  NodeStatus tick() override { return NodeStatus::Idle; }
};

TEST(Engine, AUserNodeReturningIdleFailsAndIsReportedOnce) {
  EngineFixture f;
  f.registry.add<ReturnsIdle>("ReturnsIdle", Placement::Any);
  TreeBuilder b;
  b.sequence("root").user("bad", "ReturnsIdle").alwaysSuccess("after").end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Failure);
  EXPECT_EQ(tree->tickOnce(), S::Failure);
  ASSERT_EQ(f.diagnostics.size(), 1u);
  EXPECT_EQ(f.diagnostics[0].path, "root/bad");
}

/// Throws from every hook, like a user node with a bug.
class Throws final : public StatefulActionNode {
 public:
  static PortList providedPorts() { return {}; }
  explicit Throws(const NodeContext&) {}
  NodeStatus onStart() override { return ++starts == 1 ? NodeStatus::Running : fail(); }
  NodeStatus onRunning() override { return fail(); }
  void onHalted() override { throw std::logic_error("halt hook broke"); }
  int starts = 0;

 private:
  static NodeStatus fail() { throw std::runtime_error("sensor gone"); }
};

TEST(Engine, AUserNodeThatThrowsFailsAndIsReportedOnceAndTheTreeGoesOn) {
  EngineFixture f;
  f.registry.add<Throws>("Throws", Placement::Any);
  TreeBuilder b;
  b.fallback("root").user("bad", "Throws").alwaysSuccess("after").end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Running);  // its first start succeeds
  EXPECT_EQ(tree->tickOnce(), S::Success) << "onRunning threw: FAILURE, then the fallback";
  EXPECT_EQ(statusOf(*tree, "root/bad"), S::Idle);
  EXPECT_EQ(tree->tickOnce(), S::Success) << "onStart threw";
  EXPECT_EQ(tree->tickOnce(), S::Success);
  ASSERT_EQ(f.diagnostics.size(), 1u) << "reported once";
  EXPECT_EQ(f.diagnostics[0].path, "root/bad");
  EXPECT_NE(f.diagnostics[0].message.find("the node threw: sensor gone"), std::string::npos)
      << f.diagnostics[0].message;
  // Its halt hook throwing does not escape either.
  TreeBuilder h;
  h.sequence("root").user("bad", "Throws").end();
  EngineFixture g;
  g.registry.add<Throws>("Throws", Placement::Any);
  auto halted = g.make(h);
  EXPECT_EQ(halted->tickOnce(), S::Running);
  EXPECT_NO_THROW(halted->halt());
  EXPECT_EQ(statusOf(*halted, "root/bad"), S::Idle);
  ASSERT_EQ(g.diagnostics.size(), 1u);
  EXPECT_NE(g.diagnostics[0].message.find("halt hook broke"), std::string::npos);
}

TEST(Engine, UnknownUserNodeTypesFailToLoadNamingThePath) {
  EngineFixture f;
  TreeBuilder b;
  b.sequence("root").user("x", "NoSuchNode").end();
  try {
    f.make(b);
    FAIL() << "expected LoadError";
  } catch (const LoadError& e) {
    EXPECT_NE(std::string(e.what()).find("root/x: unknown node type 'NoSuchNode'"),
              std::string::npos)
        << e.what();
  }
}

TEST(Engine, SpecValidationRejectsWrongChildCounts) {
  TreeBuilder b;
  b.ifThenElse("root").alwaysSuccess("only").end();
  EXPECT_THROW(b.build(), SpecError);
}

TEST(Engine, NodeStateIsFortyBytesAndTheTreeIsSmall) {
  EngineFixture f;
  TreeBuilder b;
  b.sequence("root");
  for (int i = 0; i < 1000; ++i) b.alwaysSuccess(std::string("n").append(std::to_string(i)));
  b.end();
  auto tree = f.make(b);
  EXPECT_LT(tree->footprint() / tree->size(), 100u);
}

// ---------------------------------------------------------------------------------------------
// ForEach: one instance of the body per live robot (robot_directory.h).

/// The planner of `for each r: Turtle { r.Go(); }`: the body is a client of each robot's `~/go`.
TEST(ForEach, WithoutRobotsItIsRunningAndBuildsNothing) {
  FleetFixture f;
  f.makePlanner();
  EXPECT_EQ(f.round(), S::Running);
  EXPECT_EQ(f.round(), S::Running);
  EXPECT_TRUE(f.live().empty());
  EXPECT_EQ(f.fleet.clientsMade(), 0u);
  // The template itself is never ticked.
  EXPECT_EQ(statusOf(*f.planner, "each/go"), S::Idle);
}

TEST(ForEach, WithoutADirectoryItStaysRunning) {
  EngineFixture f;
  auto tree = f.make(forEachPlanner());
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_TRUE(tree->instanceRobots(0).empty());
}

TEST(ForEach, AJoiningRobotGetsAnInstanceAndItsChannelTheSameTick) {
  FleetFixture f;
  f.makePlanner();
  EXPECT_EQ(f.round(), S::Running);
  f.planner->wakeSignal().consume();
  Tree& t1 = f.startRobot("t1", "RRS");
  f.fleet.join("Turtle", "t1");
  EXPECT_TRUE(f.planner->wakeSignal().consume()) << "a join wakes the tick loop";
  EXPECT_EQ(f.round(), S::Running);
  EXPECT_EQ(f.live(), std::vector<std::string>{"t1"});
  EXPECT_EQ(f.fleet.clientsMade(), 1u);
  const Tree* inst = f.planner->instance(0, "t1");
  ASSERT_NE(inst, nullptr);
  EXPECT_EQ(inst->status(0), S::Running);
  // The goal reached t1's server in that round, with the command value.
  EXPECT_EQ(statusOf(t1, "serve/work"), S::Running);
  EXPECT_EQ(t1.blackboard().value(0), Value(std::int64_t{7}));
  f.round();                         // work: R
  EXPECT_EQ(f.round(), S::Running);  // work: S, reply on its way
  EXPECT_EQ(f.round(), S::Success) << "every live instance succeeded";
  EXPECT_EQ(countersOf(t1, "serve/work").starts, 1);
}

TEST(ForEach, StatusIsParallelAllOverTheLiveInstances) {
  FleetFixture f;
  f.makePlanner();
  f.startRobot("t1", "S");
  f.startRobot("t2", "RRRRF");
  f.fleet.join("Turtle", "t1");
  f.fleet.join("Turtle", "t2");
  NodeStatus s = S::Running;
  int rounds = 0;
  for (; s == S::Running && rounds < 20; ++rounds) {
    s = f.round();
    if (s == S::Running && rounds >= 2) {
      // t1 finished long ago; it waits for t2 and is not restarted.
      EXPECT_EQ(countersOf(*f.robots["t1"], "serve/work").starts, 1);
    }
  }
  EXPECT_EQ(s, S::Failure) << "one instance failed, after all finished";
  EXPECT_GT(rounds, 4);
  // The next tick starts every instance again.
  EXPECT_EQ(f.round(), S::Running);
  f.round();
  EXPECT_EQ(countersOf(*f.robots["t1"], "serve/work").starts, 2);
}

TEST(ForEach, ARobotThatLeavesHasItsInstanceHaltedAndOneThatRejoinsStartsAfresh) {
  FleetFixture f;
  f.makePlanner();
  Tree& t1 = f.startRobot("t1", "R");
  f.startRobot("t2", "R");
  f.fleet.join("Turtle", "t1");
  f.fleet.join("Turtle", "t2");
  f.round();
  f.round();
  EXPECT_EQ(f.live(), (std::vector<std::string>{"t1", "t2"}));
  EXPECT_EQ(statusOf(t1, "serve/work"), S::Running);

  f.fleet.leave("Turtle", "t1");
  EXPECT_EQ(f.round(), S::Running);
  EXPECT_EQ(f.live(), std::vector<std::string>{"t2"});
  EXPECT_EQ(f.planner->instance(0, "t1"), nullptr);
  // The halted instance cancelled its goal: t1's server halted the action.
  EXPECT_EQ(statusOf(t1, "serve/work"), S::Idle);
  EXPECT_EQ(countersOf(t1, "serve/work").halts, 1);
  EXPECT_EQ(statusOf(*f.robots["t2"], "serve/work"), S::Running);

  f.fleet.join("Turtle", "t1");
  f.round();
  EXPECT_EQ(f.live(), (std::vector<std::string>{"t1", "t2"}));
  EXPECT_EQ(statusOf(t1, "serve/work"), S::Running) << "a fresh goal, not dropped as a duplicate";
  EXPECT_EQ(countersOf(t1, "serve/work").starts, 2);
  EXPECT_EQ(f.fleet.clientsMade(), 3u);
}

TEST(ForEach, HaltingTheTreeHaltsEveryInstance) {
  FleetFixture f;
  f.makePlanner();
  Tree& t1 = f.startRobot("t1", "R");
  f.fleet.join("Turtle", "t1");
  f.round();
  f.planner->halt();
  EXPECT_EQ(f.planner->status(), S::Idle);
  EXPECT_EQ(f.planner->instance(0, "t1")->status(0), S::Idle);
  t1.tickOnce();
  EXPECT_EQ(countersOf(t1, "serve/work").halts, 1);
  // Still a live robot: the next tick starts its instance again.
  f.round();
  EXPECT_EQ(f.planner->instance(0, "t1")->status(0), S::Running);
}

TEST(ForEach, NeedsAChannelFactoryWhenItHasRobotsAndChannels) {
  EngineFixture f;
  transport::InProcessFleet fleet;
  TreeOptions o;
  o.registry = &f.registry;
  o.robots = &fleet.directory();
  EXPECT_THROW(std::make_unique<Tree>(forEachPlanner(), std::move(o)), LoadError);
}

TEST(ForEach, TheTransitionLogShowsInstancesStartAndHaltUnderTheTemplatesIds) {
  FleetFixture f;
  f.makePlanner();
  const std::string path =
      (std::filesystem::temp_directory_path() / ("canopy_foreach_" + std::to_string(getpid())))
          .string();
  {
    TransitionLog log(path, *f.planner);
    f.planner->setTransitionLog(&log);
    f.startRobot("t1", "R");
    f.round();  // t=0: no robots
    f.fleet.join("Turtle", "t1");
    f.round();  // t=10ms: t1's instance starts
    f.round();
    f.fleet.leave("Turtle", "t1");
    f.round();  // t=30ms: halted
  }
  const TraceSet trace = TraceSet::load({path});
  std::remove(path.c_str());
  const std::int32_t go = f.planner->find("each/go");
  ASSERT_GE(go, 0);
  std::vector<std::pair<std::int64_t, std::string>> seen;
  for (const TraceRecord& r : trace.records()) {
    if (r.node == static_cast<std::uint32_t>(go)) {
      seen.emplace_back(r.time.count() / 1'000'000,
                        std::string(toString(r.from)) + ">" + std::string(toString(r.to)));
    }
  }
  const std::vector<std::pair<std::int64_t, std::string>> expected{{10, "IDLE>RUNNING"},
                                                                   {30, "RUNNING>IDLE"}};
  EXPECT_EQ(seen, expected);
}

/// What a TreeView prints while `run` drives the fleet.
template <class F>
std::string viewOutput(FleetFixture& f, bool in_place, F&& run) {
  char* buffer = nullptr;
  std::size_t size = 0;
  std::FILE* out = open_memstream(&buffer, &size);
  {
    TreeView view(*f.planner, out, in_place, std::chrono::milliseconds(0));
    f.planner->setObserver(&view);
    run();
    view.flush();
    f.planner->setObserver(nullptr);
  }
  std::fclose(out);
  std::string text(buffer, size);
  std::free(buffer);
  return text;
}

TEST(ForEach, TheConsoleViewShowsEachInstanceUnderItsRobot) {
  FleetFixture f;
  f.twoRobots("RS", "RRRRRRS");
  const std::string plain = viewOutput(f, false, [&] {
    f.joinBoth();
    for (int i = 0; i < 4; ++i) f.round();
    f.fleet.leave("Turtle", "t2");  // still running: its instance is halted
    f.round();
  });
  auto at = [&](std::string_view line) { return plain.find(line); };
  const std::size_t t1_runs = at("     0.000  each[t1]/go  IDLE -> RUNNING\n");
  const std::size_t t2_runs = at("     0.000  each[t2]/go  IDLE -> RUNNING\n");
  const std::size_t t1_done = at("     0.020  each[t1]/go  RUNNING -> SUCCESS\n");
  const std::size_t t2_halted = at("     0.040  each[t2]/go  RUNNING -> IDLE\n");
  ASSERT_NE(t1_runs, std::string::npos) << plain;
  ASSERT_NE(t1_done, std::string::npos) << plain;
  ASSERT_NE(t2_runs, std::string::npos) << plain;
  ASSERT_NE(t2_halted, std::string::npos) << plain;
  EXPECT_LT(t1_runs, t2_runs) << "instances in robot order";
  EXPECT_LT(t1_runs, t1_done);
  EXPECT_LT(t2_runs, t2_halted);
  EXPECT_EQ(plain.find("  each/go  "), std::string::npos) << "the template never runs";
  // t2 left: nothing more of it.
  EXPECT_EQ(plain.find("each[t2]", plain.find('\n', t2_halted)), std::string::npos) << plain;

  // In place: the last frame draws the live instances where the template would be.
  FleetFixture g;
  g.twoRobots("RRRRRRS", "RRRRRRS");
  const std::string frames = viewOutput(g, true, [&] {
    g.joinBoth();
    for (int i = 0; i < 3; ++i) g.round();
  });
  const std::string last = frames.substr(frames.rfind("\x1b[J") + 3);
  EXPECT_NE(last.find("each  \x1b[33mRUNNING"), std::string::npos) << last;
  const std::size_t t1 = last.find("  [t1]  \x1b[33mRUNNING");
  const std::size_t t2 = last.find("  [t2]  \x1b[33mRUNNING");
  ASSERT_NE(t1, std::string::npos) << last;
  ASSERT_NE(t2, std::string::npos) << last;
  EXPECT_LT(t1, t2);
  EXPECT_NE(last.find("    go  \x1b[33mRUNNING", t1), std::string::npos) << last;
}

TEST(ForEach, EachInstancesLogLinesNameItsRobot) {
  FleetFixture f;
  f.twoRobots("RS", "RRRS");
  const std::string path =
      (std::filesystem::temp_directory_path() / ("canopy_foreach2_" + std::to_string(getpid())))
          .string();
  {
    TransitionLog log(path, *f.planner);
    f.planner->setTransitionLog(&log);
    f.joinBoth();
    for (int i = 0; i < 8 && f.round() == S::Running; ++i) {
    }
    f.fleet.leave("Turtle", "t1");
    f.fleet.join("Turtle", "t1");  // rejoins: the same instance id in the log
    f.round();
  }
  const TraceSet trace = TraceSet::load({path});
  std::remove(path.c_str());
  ASSERT_EQ(trace.hosts().size(), 1u);
  const TraceHost& host = trace.hosts()[0];
  ASSERT_EQ(host.instances.size(), 2u) << "one per robot, a rejoin reuses its id";
  const std::uint32_t each = static_cast<std::uint32_t>(f.planner->find("each"));
  for (const TraceInstance& inst : host.instances) EXPECT_EQ(inst.foreach_node, each);

  // The instance's client: one line per transition, each naming its robot.
  std::map<std::string, std::vector<std::string>> lines;
  for (const TraceRecord& r : trace.records()) {
    if (trace.path(r).ends_with("/go")) lines[trace.path(r)].push_back(trace.format(r));
  }
  ASSERT_EQ(lines.size(), 2u);
  ASSERT_TRUE(lines.contains("each[t1]/go"));
  ASSERT_TRUE(lines.contains("each[t2]/go"));
  EXPECT_NE(lines["each[t1]/go"].front().find("tpu  each[t1]/go  IDLE -> RUNNING"),
            std::string::npos)
      << lines["each[t1]/go"].front();
  // t1 finishes two rounds before t2: its SUCCESS comes first, and both are told apart.
  std::vector<std::string> successes;
  for (const TraceRecord& r : trace.records()) {
    if (r.to == S::Success && trace.path(r).ends_with("/go")) successes.push_back(trace.path(r));
  }
  EXPECT_EQ(successes, (std::vector<std::string>{"each[t1]/go", "each[t2]/go"}));

  // Filters: by robot, and by the instance-qualified path.
  TraceFilter by_robot;
  by_robot.robot = "t2";
  const std::vector<TraceRecord> t2 = trace.select(by_robot);
  ASSERT_FALSE(t2.empty());
  for (const TraceRecord& r : t2) EXPECT_TRUE(trace.path(r).starts_with("each[t2]"));
  TraceFilter by_path;
  by_path.node = "each[t1]";
  const std::vector<TraceRecord> t1 = trace.select(by_path);
  ASSERT_FALSE(t1.empty());
  for (const TraceRecord& r : t1) EXPECT_TRUE(trace.path(r).starts_with("each[t1]"));
  TraceFilter template_path;
  template_path.node = "each/go";  // the body's plain path keeps every robot's records
  EXPECT_EQ(trace.select(template_path).size(),
            lines["each[t1]/go"].size() + lines["each[t2]/go"].size());

  // The state at a moment shows each instance under its robot.
  const std::string state = trace.formatState(0, Duration{15'000'000});
  EXPECT_NE(state.find("each[t1]:\n    go  RUNNING"), std::string::npos) << state;
  EXPECT_NE(state.find("each[t2]:\n    go  RUNNING"), std::string::npos) << state;
}

}  // namespace
}  // namespace canopy::engine
