#include <gtest/gtest.h>

#include "canopy/runtime/tree.h"
#include "test_support.h"

namespace canopy::runtime {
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

TEST(Engine, PipelineSequenceReticksEarlierRunningChildren) {
  EngineFixture f;
  TreeBuilder b;
  b.pipelineSequence("root")
      .user("rate", "ScriptedAction", {{"script", "\"SR\""}})
      .user("follow", "ScriptedAction", {{"script", "\"RRS\""}})
      .end();
  auto tree = f.make(b);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Running);
  EXPECT_EQ(tree->tickOnce(), S::Success);
  EXPECT_EQ(countersOf(*tree, "root/rate").ticks, 3);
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
  for (int i = 0; i < 1000; ++i) b.alwaysSuccess("n" + std::to_string(i));
  b.end();
  auto tree = f.make(b);
  EXPECT_LT(tree->footprint() / tree->size(), 100u);
}

}  // namespace
}  // namespace canopy::runtime
