// The protocol of docs/protocol.md on transport::InProcessActionChannel: the same cases as
// dds_protocol_test.cpp, with a server tree in this process, so they run in microseconds.

#include <gtest/gtest.h>

#include "canopy/engine/registry.h"
#include "canopy/engine/remote_channel.h"
#include "canopy/engine/testing/scripted_nodes.h"
#include "canopy/engine/tree.h"
#include "canopy/format/tree_spec.h"
#include "canopy/transport/in_process.h"

namespace canopy::engine {

using namespace canopy::format;
namespace {

constexpr const char* kChannel = "/robot1/navigate";

struct ServerSide {
  explicit ServerSide(const std::string& script) {
    testing::registerScriptedNodes(registry);
    directory.addServer(kChannel, channel.server());
    TreeBuilder b("robot");
    b.slot("target", Pose2D{}).slot("pose", Pose2D{});
    b.channel(kChannel, ChannelRole::Server, {"target"}, {"pose"});
    b.serverRoot("serve", kChannel)
        .sequence("navigate")
        .user("drive", "ScriptedAction", {{"script", "\"" + script + "\""}})
        .script("arrive", "load target; store pose")
        .end();
    TreeOptions options;
    options.registry = &registry;
    options.clock = &clock;
    options.channels = &directory;
    options.on_diagnostic = [](const RuntimeDiagnostic&) {};
    tree = std::make_unique<Tree>(b.build(), options);
  }
  const testing::ScriptCounters& drive() const {
    return *testing::scriptCounters(*tree,
                                    static_cast<std::uint32_t>(tree->find("serve/navigate/drive")));
  }
  void start(std::uint64_t id, Value target = Pose2D{3, 4, 0}) {
    channel.client().send({id, GoalMessageKind::Goal, {std::move(target)}});
  }
  void cancel(std::uint64_t id) { channel.client().send({id, GoalMessageKind::Cancel, {}}); }
  std::vector<ReplyKind> replies(std::uint64_t id) {
    std::vector<ReplyKind> out;
    ReplyMessage r;
    while (channel.client().poll(r)) {
      if (r.goal_id == id) out.push_back(r.kind);
      last_state = r.state;
    }
    return out;
  }
  NodeRegistry registry;
  MockClock clock;
  transport::InProcessActionChannel channel{kChannel};
  ChannelDirectory directory;
  std::unique_ptr<Tree> tree;
  std::vector<Value> last_state;
};

using K = ReplyKind;

TEST(InProcessProtocol, GoalIsAcceptedRunsAndSucceedsWithTheServersState) {
  ServerSide s("RS");
  s.start(1);
  s.tree->tickOnce();
  s.tree->tickOnce();
  EXPECT_EQ(s.replies(1), (std::vector<K>{K::Accepted, K::Running, K::Succeeded}));
  EXPECT_EQ(s.last_state, (std::vector<Value>{Value(Pose2D{3, 4, 0})}));
}

TEST(InProcessProtocol, ARunningActionCostsNoMessagePerTick) {
  ServerSide s("R");
  s.start(1);
  for (int i = 0; i < 100; ++i) s.tree->tickOnce();
  EXPECT_EQ(s.replies(1), (std::vector<K>{K::Accepted, K::Running}));
}

TEST(InProcessProtocol, AGoalOfTheWrongTypeIsRejected) {
  ServerSide s("S");
  s.start(1, Value(1.5));
  s.tree->tickOnce();
  EXPECT_EQ(s.replies(1), (std::vector<K>{K::Rejected}));
  EXPECT_EQ(s.drive().starts, 0);
}

TEST(InProcessProtocol, CancelHaltsTheServersSubtree) {
  ServerSide s("R");
  s.start(1);
  s.tree->tickOnce();
  s.cancel(1);
  s.tree->tickOnce();
  EXPECT_EQ(s.drive().halts, 1);
  EXPECT_EQ(s.replies(1), (std::vector<K>{K::Accepted, K::Running, K::Canceled}));
}

TEST(InProcessProtocol, ACancelBeforeItsGoalMeansTheGoalNeverStarts) {
  ServerSide s("R");
  s.cancel(1);
  s.tree->tickOnce();
  EXPECT_TRUE(s.replies(1).empty());
  s.start(1);
  s.tree->tickOnce();
  EXPECT_EQ(s.replies(1), (std::vector<K>{K::Canceled}));
  EXPECT_EQ(s.drive().starts, 0);
}

TEST(InProcessProtocol, TheSameGoalIdSentTwiceRunsOnce) {
  ServerSide s("RRS");
  s.start(1);
  s.tree->tickOnce();
  s.start(1);
  for (int i = 0; i < 3; ++i) s.tree->tickOnce();
  EXPECT_EQ(s.replies(1), (std::vector<K>{K::Accepted, K::Running, K::Succeeded}));
  EXPECT_EQ(s.drive().starts, 1);
  s.start(1);  // also after it ended
  s.tree->tickOnce();
  EXPECT_TRUE(s.replies(1).empty());
}

TEST(InProcessProtocol, ANewGoalPreemptsTheRunningOne) {
  ServerSide s("R");
  s.start(1);
  s.tree->tickOnce();
  s.start(2);
  s.tree->tickOnce();
  EXPECT_EQ(s.drive().halts, 1);
  EXPECT_EQ(s.drive().starts, 2);
  ReplyMessage r;
  std::vector<std::pair<std::uint64_t, K>> all;
  while (s.channel.client().poll(r)) all.emplace_back(r.goal_id, r.kind);
  EXPECT_EQ(
      all,
      (std::vector<std::pair<std::uint64_t, K>>{
          {1, K::Accepted}, {1, K::Running}, {1, K::Canceled}, {2, K::Accepted}, {2, K::Running}}));
}

TEST(InProcessProtocol, LosingTheServerFailsTheOutstandingGoalOnly) {
  ServerSide s("R");
  s.start(1);
  s.tree->tickOnce();
  s.channel.loseServer();
  EXPECT_EQ(s.replies(1), (std::vector<K>{K::Accepted, K::Running, K::ServerLost}));
  s.channel.loseServer();  // nothing outstanding any more
  EXPECT_TRUE(s.replies(1).empty());
}

// Planner restart resync (docs/protocol.md): the same cases as the DDS tests, in microseconds.
TEST(InProcessProtocol, ARestartedClientResumesTheRunningGoalWithTheSameCommand) {
  ServerSide s("RRRS");
  s.start(1);
  s.tree->tickOnce();
  s.channel.restartClient();
  s.start(1);  // the restarted planner's engine counts from 1 again, in a new session
  s.tree->tickOnce();
  EXPECT_EQ(s.replies(1), (std::vector<K>{K::Running}));
  for (int i = 0; i < 3; ++i) s.tree->tickOnce();
  EXPECT_EQ(s.replies(1), (std::vector<K>{K::Succeeded}));
  EXPECT_EQ(s.last_state, (std::vector<Value>{Value(Pose2D{3, 4, 0})}));
  EXPECT_EQ(s.drive().starts, 1);
  EXPECT_EQ(s.drive().halts, 0);
}

TEST(InProcessProtocol, ARestartedClientGetsTheResultOfAGoalThatAlreadySucceeded) {
  ServerSide s("S");
  s.start(1);
  s.tree->tickOnce();
  EXPECT_EQ(s.replies(1), (std::vector<K>{K::Accepted, K::Succeeded}));
  s.channel.restartClient();
  s.start(1);
  s.tree->tickOnce();
  EXPECT_EQ(s.replies(1), (std::vector<K>{K::Succeeded}));
  EXPECT_EQ(s.last_state, (std::vector<Value>{Value(Pose2D{3, 4, 0})}));
  EXPECT_EQ(s.drive().starts, 1);
  s.start(2);  // only the first goal of a session is adopted: the same command runs again
  s.tree->tickOnce();
  EXPECT_EQ(s.replies(2), (std::vector<K>{K::Accepted, K::Succeeded}));
  EXPECT_EQ(s.drive().starts, 2);
}

TEST(InProcessProtocol, ARestartedClientWithAnotherCommandPreempts) {
  ServerSide s("R");
  s.start(1);
  s.tree->tickOnce();
  s.channel.restartClient();
  s.start(1, Pose2D{5, 6, 0});
  s.tree->tickOnce();
  EXPECT_EQ(s.drive().halts, 1);
  EXPECT_EQ(s.drive().starts, 2);
  EXPECT_EQ(s.replies(1), (std::vector<K>{K::Accepted, K::Running}));
}

TEST(InProcessProtocol, ResyncCanBeTurnedOff) {
  ServerSide s("R");
  s.start(1);
  s.tree->tickOnce();
  s.channel.restartClient(/*resync=*/false);
  s.start(1);
  s.tree->tickOnce();
  EXPECT_EQ(s.drive().starts, 2);
}

TEST(InProcessProtocol, CancelingAnAdoptedGoalHaltsTheServersSubtree) {
  ServerSide s("R");
  s.start(1);
  s.tree->tickOnce();
  s.channel.restartClient();
  s.start(1);
  s.tree->tickOnce();
  s.cancel(1);
  s.tree->tickOnce();
  EXPECT_EQ(s.drive().halts, 1);
  EXPECT_EQ(s.replies(1), (std::vector<K>{K::Running, K::Canceled}));
}

TEST(InProcessProtocol, AClientTreeFailsWhenItsServerIsLost) {
  NodeRegistry registry;
  MockClock clock;
  transport::InProcessActionChannel channel{kChannel};
  ChannelDirectory directory;
  directory.addClient(kChannel, channel.client());
  TreeBuilder b("planner");
  b.slot("goal", Pose2D{1, 2, 0}).slot("pose", Pose2D{});
  b.channel(kChannel, ChannelRole::Client, {"goal"}, {"pose"});
  b.actionClient("root", kChannel);
  TreeOptions options;
  options.registry = &registry;
  options.clock = &clock;
  options.channels = &directory;
  options.on_diagnostic = [](const RuntimeDiagnostic&) {};
  Tree planner(b.build(), options);
  EXPECT_EQ(planner.tickOnce(), NodeStatus::Running);
  GoalMessage g;
  ASSERT_TRUE(channel.server().poll(g));
  channel.server().send({g.goal_id, K::Running, {}});
  EXPECT_EQ(planner.tickOnce(), NodeStatus::Running);
  channel.loseServer();
  EXPECT_EQ(planner.tickOnce(), NodeStatus::Failure);
  ASSERT_EQ(planner.diagnostics().size(), 1u);
}

}  // namespace
}  // namespace canopy::engine
