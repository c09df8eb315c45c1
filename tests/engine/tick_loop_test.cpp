#include "canopy/engine/tick_loop.h"

#include <gtest/gtest.h>

#include "canopy/engine/remote_channel.h"
#include "canopy/transport/in_process.h"
#include "test_support.h"

namespace canopy::engine {

using namespace canopy::format;
namespace {

using namespace std::chrono_literals;
using S = NodeStatus;

/// Records the clock time of every tick of one node.
class TickTimes final : public ExecutionObserver {
 public:
  TickTimes(const Clock& clock, std::uint32_t node) : clock_(clock), node_(node) {}
  void onTicked(std::uint32_t node, NodeStatus) override {
    if (node == node_) times.push_back(clock_.now());
  }
  void onHalted(std::uint32_t) override {}
  std::vector<Duration> times;

 private:
  const Clock& clock_;
  std::uint32_t node_;
};

TEST(TickLoop, TicksAtTheFixedPeriodOnAMockClockWithoutSleeping) {
  EngineFixture f;
  TreeBuilder b;
  b.tickPeriod(100ms);
  b.user("root", "ScriptedAction", {{"script", "\"RRRRS\""}});
  auto tree = f.make(b);
  TickTimes times(f.clock, 0);
  tree->setObserver(&times);
  TickLoop loop(*tree);
  EXPECT_EQ(loop.run(), S::Success);
  EXPECT_EQ(times.times, (std::vector<Duration>{0ms, 100ms, 200ms, 300ms, 400ms}));
  EXPECT_EQ(loop.earlyTicks(), 0u);
}

TEST(TickLoop, TimerDeadlinesTickBetweenPeriods) {
  EngineFixture f;
  TreeBuilder b;
  b.tickPeriod(100ms);
  b.sleep("root", 30ms);
  auto tree = f.make(b);
  TickLoop loop(*tree);
  EXPECT_EQ(loop.run(), S::Success);
  EXPECT_EQ(f.clock.now(), 30ms);
  EXPECT_EQ(loop.ticks(), 2u);
  EXPECT_EQ(loop.earlyTicks(), 1u);
}

TEST(TickLoop, StopsAtTheTimeLimit) {
  EngineFixture f;
  TreeBuilder b;
  b.tickPeriod(100ms);
  b.user("root", "ScriptedAction", {{"script", "\"R\""}});
  auto tree = f.make(b);
  TickLoop loop(*tree);
  EXPECT_EQ(loop.run(1s), S::Running);
  EXPECT_EQ(loop.ticks(), 10u);
  EXPECT_EQ(f.clock.now(), 1s);
}

TEST(TickLoop, AReplyArrivingBetweenPeriodsIsHandledAtOnce) {
  EngineFixture f;
  transport::InProcessActionChannel channel;
  ChannelDirectory directory;
  directory.addClient("/r1/nav", channel.client());
  TreeBuilder b("planner");
  b.tickPeriod(100ms).slot("goal", Pose2D{1, 2, 0}).slot("pose", Pose2D{});
  b.channel("/r1/nav", ChannelRole::Client, {"goal"}, {"pose"});
  b.actionClient("root", "/r1/nav");
  TreeOptions options;
  options.registry = &f.registry;
  options.clock = &f.clock;
  options.channels = &directory;
  Tree tree(b.build(), options);
  // The "robot" answers at 30 ms and 130 ms, on another thread of control.
  f.clock.at(30ms, [&] {
    GoalMessage goal;
    ASSERT_TRUE(channel.server().poll(goal));
    EXPECT_EQ(goal.command, (std::vector<Value>{Value(Pose2D{1, 2, 0})}));
    channel.server().send({goal.goal_id, ReplyKind::Accepted, {}});
    f.clock.at(130ms, [&, id = goal.goal_id] {
      channel.server().send({id, ReplyKind::Succeeded, {Value(Pose2D{1, 2, 0.5})}});
    });
  });
  TickTimes times(f.clock, 0);
  tree.setObserver(&times);
  TickLoop loop(tree);
  EXPECT_EQ(loop.run(), S::Success);
  EXPECT_EQ(times.times, (std::vector<Duration>{0ms, 30ms, 100ms, 130ms}));
  EXPECT_EQ(tree.blackboard().get<Pose2D>("pose"), (Pose2D{1, 2, 0.5}));
}

TEST(TickLoop, StopFromAnotherThreadEndsARealTimeLoop) {
  EngineFixture f;
  TreeBuilder b;
  b.tickPeriod(10s);
  b.user("root", "ScriptedAction", {{"script", "\"R\""}});
  TreeOptions options;
  options.registry = &f.registry;
  Tree tree(b.build(), options);  // steady clock
  TickLoop loop(tree);
  std::thread stopper([&] { loop.stop(); });
  const auto begin = std::chrono::steady_clock::now();
  loop.run();
  stopper.join();
  EXPECT_LT(std::chrono::steady_clock::now() - begin, 5s);
}

// TickGroup: the same rule for several trees on one thread.

/// A robot's tree in a group: a scripted action on its own channel's server side is not needed;
/// a ScriptedAction that runs `script` again whenever its root finishes.
std::unique_ptr<Tree> scripted(EngineFixture& f, const char* script, Duration period = 100ms) {
  TreeBuilder b;
  b.tickPeriod(period);
  b.user("root", "ScriptedAction", {{"script", script}});
  return f.make(b);
}

TEST(TickGroup, TreesDueAtTheSameInstantAreTickedInOnePassLikeTheirOwnLoops) {
  EngineFixture f;
  auto a = scripted(f, "\"RRRS\"");
  auto b = scripted(f, "\"RRRRRS\"");
  TickTimes ta(f.clock, 0);
  TickTimes tb(f.clock, 0);
  a->setObserver(&ta);
  b->setObserver(&tb);
  TickGroup group(f.clock);
  std::vector<NodeStatus> finished;
  auto once = [&](NodeStatus s) {
    finished.push_back(s);
    return false;  // leaves the group
  };
  group.add(*a, 0ms, once);
  group.add(*b, 0ms, once);
  group.run(1s);
  EXPECT_EQ(ta.times, (std::vector<Duration>{0ms, 100ms, 200ms, 300ms}));
  EXPECT_EQ(tb.times, (std::vector<Duration>{0ms, 100ms, 200ms, 300ms, 400ms, 500ms}));
  EXPECT_EQ(finished, (std::vector<NodeStatus>{S::Success, S::Success}));
  EXPECT_EQ(group.size(), 0u);
  // One wake-up per instant, not one per tree.
  EXPECT_EQ(group.passes(), 6u);
}

TEST(TickGroup, AFinishedTreeKeptInTheGroupStartsAgainAtItsNextPeriod) {
  EngineFixture f;
  auto a = scripted(f, "\"RF\"");
  TickTimes ta(f.clock, 0);
  a->setObserver(&ta);
  TickGroup group(f.clock);
  int failures = 0;
  group.add(*a, 0ms, [&](NodeStatus s) {
    failures += s == S::Failure;
    return true;
  });
  group.run(450ms);
  // RF, then (one period later) RF again: 0 R, 100 F, 200 R, 300 F, 400 R.
  EXPECT_EQ(ta.times, (std::vector<Duration>{0ms, 100ms, 200ms, 300ms, 400ms}));
  EXPECT_EQ(failures, 2);
}

TEST(TickGroup, AWakeUpTicksOnlyTheTreeThatWasWoken) {
  EngineFixture f;
  transport::InProcessActionChannel channel;
  ChannelDirectory directory;
  directory.addClient("/r1/nav", channel.client());
  TreeBuilder pb("planner");
  pb.tickPeriod(100ms).slot("goal", Pose2D{1, 2, 0}).slot("pose", Pose2D{});
  pb.channel("/r1/nav", ChannelRole::Client, {"goal"}, {"pose"});
  pb.actionClient("root", "/r1/nav");
  TreeOptions options;
  options.registry = &f.registry;
  options.clock = &f.clock;
  options.channels = &directory;
  Tree client(pb.build(), options);
  auto other = scripted(f, "\"R\"");
  f.clock.at(30ms, [&] {
    GoalMessage goal;
    ASSERT_TRUE(channel.server().poll(goal));
    channel.server().send({goal.goal_id, ReplyKind::Accepted, {}});
    f.clock.at(130ms, [&, id = goal.goal_id] {
      channel.server().send({id, ReplyKind::Succeeded, {Value(Pose2D{1, 2, 0.5})}});
    });
  });
  TickTimes tc(f.clock, 0);
  TickTimes to(f.clock, 0);
  client.setObserver(&tc);
  other->setObserver(&to);
  TickGroup group(f.clock);
  group.add(*other, 0ms, {});
  group.add(client, 0ms, {});
  group.run(250ms);
  // The same trace as the client's own TickLoop (TickLoop.AReplyArrivingBetweenPeriods...).
  EXPECT_EQ(tc.times, (std::vector<Duration>{0ms, 30ms, 100ms, 130ms}));
  EXPECT_EQ(to.times, (std::vector<Duration>{0ms, 100ms, 200ms}));
  EXPECT_EQ(client.blackboard().get<Pose2D>("pose"), (Pose2D{1, 2, 0.5}));
}

TEST(TickGroup, ARemovedTreeIsNeverTickedAgainAndOthersCarryOn) {
  EngineFixture f;
  auto a = scripted(f, "\"R\"");
  auto b = scripted(f, "\"R\"");
  TickTimes ta(f.clock, 0);
  TickTimes tb(f.clock, 0);
  a->setObserver(&ta);
  b->setObserver(&tb);
  TickGroup group(f.clock);
  const TickGroup::Id ida = group.add(*a, 0ms, {});
  group.add(*b, 0ms, {});
  f.clock.at(150ms, [&] { group.remove(ida); });
  group.run(400ms);
  EXPECT_EQ(ta.times, (std::vector<Duration>{0ms, 100ms}));
  EXPECT_EQ(tb.times, (std::vector<Duration>{0ms, 100ms, 200ms, 300ms}));
  // Its signal no longer reaches the group.
  a->wakeSignal().notify();
  EXPECT_EQ(group.size(), 1u);
}

TEST(TickGroup, TreesAddedAndStoppedFromOtherThreadsOnARealClock) {
  EngineFixture f;
  TreeOptions options;
  options.registry = &f.registry;
  TreeBuilder b;
  b.tickPeriod(10ms);
  b.user("root", "ScriptedAction", {{"script", "\"R\""}});
  SteadyClock clock;
  options.clock = &clock;
  Tree a(b.build(), options);
  Tree c(b.build(), options);
  TickGroup group(clock);
  group.add(a, 0ms, {});
  std::thread worker([&] { group.run(); });
  while (a.tickCount() < 3) std::this_thread::sleep_for(1ms);
  group.add(c, 0ms, {});
  while (c.tickCount() < 3) std::this_thread::sleep_for(1ms);
  group.stop();
  worker.join();
  EXPECT_GE(a.tickCount(), c.tickCount());
}

}  // namespace
}  // namespace canopy::engine
