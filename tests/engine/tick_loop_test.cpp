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

}  // namespace
}  // namespace canopy::engine
