#include "canopy/engine/transition_log.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "canopy/transport/in_process.h"
#include "hand_log.h"
#include "test_support.h"

namespace canopy::engine {

using namespace canopy::format;
namespace {

using namespace std::chrono_literals;
using S = NodeStatus;

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          (name + "." + std::to_string(::getpid()) + ".cnpytrc"))
      .string();
}

TEST(TransitionLog, RecordsEveryStatusChangeAndReadsBack) {
  EngineFixture f;
  TreeBuilder b("robot1");
  b.reactiveSequence("root")
      .user("ok", "ScriptedCondition", {{"script", "\"SF\""}})
      .user("move", "ScriptedAction", {{"script", "\"R\""}})
      .end();
  auto tree = f.make(b);
  const std::string path = tempPath("log1");
  {
    TransitionLog log(path, *tree, 2);  // a tiny buffer: flushes mid-run too
    tree->setTransitionLog(&log);
    tree->tickOnce();
    f.clock.advance(100ms);
    tree->tickOnce();
    tree->setTransitionLog(nullptr);
    EXPECT_EQ(log.recordCount(), 8u);
  }
  const TraceSet trace = TraceSet::load({path});
  std::filesystem::remove(path);
  ASSERT_EQ(trace.hosts().size(), 1u);
  EXPECT_EQ(trace.hosts()[0].name, "robot1");
  EXPECT_EQ(trace.hosts()[0].paths, (std::vector<std::string>{"root", "root/ok", "root/move"}));
  std::vector<std::string> lines;
  for (const TraceRecord& r : trace.records()) lines.push_back(trace.format(r));
  // Tick 1: ok SUCCESS then reset by the reactive sequence when move runs; tick 2: ok fails,
  // children are reset in order (move is halted), root fails.
  EXPECT_EQ(lines, (std::vector<std::string>{
                       "     0.000000000  robot1  root/ok  IDLE -> SUCCESS",
                       "     0.000000000  robot1  root/move  IDLE -> RUNNING",
                       "     0.000000000  robot1  root/ok  SUCCESS -> IDLE",
                       "     0.000000000  robot1  root  IDLE -> RUNNING",
                       "     0.100000000  robot1  root/ok  IDLE -> FAILURE",
                       "     0.100000000  robot1  root/ok  FAILURE -> IDLE",
                       "     0.100000000  robot1  root/move  RUNNING -> IDLE",
                       "     0.100000000  robot1  root  RUNNING -> FAILURE",
                   }));
  const auto at_50ms = trace.stateAt(0, 50ms);
  EXPECT_EQ(at_50ms, (std::vector<S>{S::Running, S::Idle, S::Running}));
  EXPECT_EQ(trace.formatState(0, 50ms), "root  RUNNING\n  ok  IDLE\n  move  RUNNING\n");
  TraceFilter only_move;
  only_move.node = "root/move";
  EXPECT_EQ(trace.select(only_move).size(), 2u);
  TraceFilter subtree;
  subtree.node = "root";
  subtree.from = 100ms;
  EXPECT_EQ(trace.select(subtree).size(), 4u);
  TraceFilter other_host;
  other_host.host = "robot2";
  EXPECT_TRUE(trace.select(other_host).empty());
}

TEST(TransitionLog, MergesHostsByTimeAndRejectsDamagedFiles) {
  EngineFixture f;
  TreeBuilder a("planner");
  a.alwaysSuccess("root");
  TreeBuilder b("robot1");
  b.alwaysFailure("root");
  auto planner = f.make(a);
  auto robot = f.make(b);
  const std::string pa = tempPath("planner"), pb = tempPath("robot");
  {
    TransitionLog la(pa, *planner), lb(pb, *robot);
    planner->setTransitionLog(&la);
    robot->setTransitionLog(&lb);
    f.clock.set(10ms);
    robot->tickOnce();
    f.clock.set(20ms);
    planner->tickOnce();
  }
  const TraceSet trace = TraceSet::load({pa, pb});
  ASSERT_EQ(trace.records().size(), 2u);
  EXPECT_EQ(trace.hosts()[trace.records()[0].host].name, "robot1");
  EXPECT_EQ(trace.hosts()[trace.records()[1].host].name, "planner");
  EXPECT_EQ(trace.findHost("planner"), 0);

  std::string bytes;
  {
    std::ifstream in(pa, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  TraceSet damaged;
  // A file cut short reads up to its last whole record and says what was cut off.
  damaged.add(bytes.substr(0, bytes.size() - 3), "cut");
  EXPECT_TRUE(damaged.records().empty());
  EXPECT_EQ(
      damaged.warnings(),
      std::vector<std::string>{fmt::format(
          "cut: the last record, at byte {}, is torn (13 of its 16 bytes)", bytes.size() - 16)});
  EXPECT_THROW(damaged.add("not a log", "junk"), std::runtime_error);
  std::filesystem::remove(pa);
  std::filesystem::remove(pb);
}

TEST(TransitionLog, InstanceDeclarationsAreCheckedAndVersionOneLogsStillRead) {
  HandLog v1(1);
  v1.record(5, 1, 0, 1, 0);
  TraceSet old;
  old.add(v1.bytes, "v1");
  ASSERT_EQ(old.records().size(), 1u);
  EXPECT_EQ(old.path(old.records()[0]), "root/body");

  HandLog good(2);
  good.declare(1, 0, "a-robot-with-a-long-name");
  good.record(7, 1, 0, 1, 1);
  TraceSet set;
  set.add(good.bytes, "good");
  ASSERT_EQ(set.records().size(), 1u);
  EXPECT_EQ(set.path(set.records()[0]), "root[a-robot-with-a-long-name]/body");

  HandLog undeclared(2);
  undeclared.record(7, 1, 0, 1, 1);
  EXPECT_THROW(TraceSet().add(undeclared.bytes, "undeclared"), std::runtime_error);
  HandLog out_of_order(2);
  out_of_order.declare(2, 0, "r");
  EXPECT_THROW(TraceSet().add(out_of_order.bytes, "order"), std::runtime_error);
  HandLog bad_node(2);
  bad_node.declare(1, 9, "r");
  EXPECT_THROW(TraceSet().add(bad_node.bytes, "node"), std::runtime_error);
  HandLog future(4);
  EXPECT_THROW(TraceSet().add(future.bytes, "future"), std::runtime_error);
  HandLog message_without_channel(3);
  message_without_channel.record(1, TransitionLog::kMessage, 0, 0, 0);
  message_without_channel.record(1, 0, 0, 0, 0);
  EXPECT_THROW(TraceSet().add(message_without_channel.bytes, "channel"), std::runtime_error);
  HandLog too_long(2);
  too_long.declare(1, 0, "r", 200);  // the payload runs past the end of the file: torn
  TraceSet long_set;
  long_set.add(too_long.bytes, "long");
  ASSERT_EQ(long_set.warnings().size(), 1u);
  EXPECT_NE(long_set.warnings()[0].find("is torn (32 of its 224 bytes)"), std::string::npos)
      << long_set.warnings()[0];
}

/// Two trees in one process joined by the in-process channel `/r1/nav`.
struct LinkedTrees : EngineFixture {
  transport::InProcessActionChannel channel;
  ChannelDirectory directory;
  LinkedTrees() {
    directory.addClient("/r1/nav", channel.client());
    directory.addServer("/r1/nav", channel.server());
  }
  TreeOptions options() {
    TreeOptions o;
    o.registry = &registry;
    o.clock = &clock;
    o.channels = &directory;
    return o;
  }
};

/// The planner's clock runs 4 s ahead of the robot's, as two machines' clocks may: by time
/// alone, everything the robot did for the goal would come before the planner sent it.
TEST(TransitionLog, HostsAreMergedInCausalOrderWhateverTheirClocksSay) {
  LinkedTrees f;
  MockClock robot_clock(std::chrono::seconds(1));
  f.clock.set(std::chrono::seconds(5));
  TreeBuilder planner("planner");
  planner.channel("/r1/nav", ChannelRole::Client, {}, {});
  planner.sequence("root").actionClient("call", "/r1/nav").end();
  TreeBuilder robot("robot1");
  robot.channel("/r1/nav", ChannelRole::Server, {}, {});
  robot.serverRoot("serve", "/r1/nav").user("drive", "ScriptedAction", {{"script", "\"S\""}});
  TreeOptions robot_options = f.options();
  robot_options.clock = &robot_clock;
  Tree client(planner.build(), f.options());
  Tree server(robot.build(), robot_options);
  const std::string pa = tempPath("causal-planner"), pb = tempPath("causal-robot");
  {
    TransitionLog la(pa, client), lb(pb, server);
    client.setTransitionLog(&la);
    server.setTransitionLog(&lb);
    EXPECT_EQ(client.tickOnce(), S::Running);  // START
    EXPECT_EQ(server.tickOnce(), S::Success);  // accepted, drive succeeded, replied
    f.clock.advance(100ms);
    robot_clock.advance(100ms);
    EXPECT_EQ(server.tickOnce(), S::Running);  // waiting for the next goal
    EXPECT_EQ(client.tickOnce(), S::Success);
  }
  const TraceSet trace = TraceSet::load({pb, pa});  // the order of the files does not matter
  std::filesystem::remove(pa);
  std::filesystem::remove(pb);
  std::vector<std::string> lines;
  for (const TraceRecord& r : trace.records()) lines.push_back(trace.format(r));
  EXPECT_EQ(lines, (std::vector<std::string>{
                       "     5.000000000  planner  root/call  IDLE -> RUNNING",
                       "     5.000000000  planner  root  IDLE -> RUNNING",
                       "     1.000000000  robot1  serve/drive  IDLE -> SUCCESS",
                       "     1.000000000  robot1  serve/drive  SUCCESS -> IDLE",
                       "     1.000000000  robot1  serve  IDLE -> SUCCESS",
                       "     1.100000000  robot1  serve  SUCCESS -> RUNNING",
                       "     5.100000000  planner  root/call  RUNNING -> SUCCESS",
                       "     5.100000000  planner  root/call  SUCCESS -> IDLE",
                       "     5.100000000  planner  root  RUNNING -> SUCCESS",
                   }));
  // The messages behind that order: START sent and taken in; ACCEPTED and SUCCEEDED sent and
  // taken in (the client reads both in its second tick).
  std::vector<std::string> messages;
  for (const TraceMessage& m : trace.messages()) {
    messages.push_back(fmt::format("{} {} {} {} {}", trace.hosts()[m.host].name,
                                   static_cast<int>(m.event), static_cast<int>(m.kind),
                                   trace.hosts()[m.host].channels[m.channel], m.goal_id & 0xffff));
  }
  EXPECT_EQ(messages, (std::vector<std::string>{
                          "robot1 1 0 /r1/nav 1",
                          "robot1 2 0 /r1/nav 1",
                          "robot1 2 3 /r1/nav 1",
                          "planner 0 0 /r1/nav 1",
                          "planner 3 0 /r1/nav 1",
                          "planner 3 3 /r1/nav 1",
                      }));
  EXPECT_EQ(trace.matchedMessages(), 3u);
  EXPECT_EQ(trace.receiptsBeforeTheirSend(), 1u);  // the robot's clock says 1 s, the send 5 s
  // The state at a time is each host's own: the robot's 1.05 s is after its goal.
  EXPECT_EQ(trace.stateAt(trace.findHost("robot1"), 1050ms), (std::vector<S>{S::Success, S::Idle}));
}

TEST(RemoteChannel, ClientAndServerTreesRunAGoalToCompletion) {
  LinkedTrees f;

  TreeBuilder planner("planner");
  planner.slot("goal", Pose2D{5, 0, 0}).slot("reached", Pose2D{});
  planner.channel("/r1/nav", ChannelRole::Client, {"goal"}, {"reached"});
  planner.actionClient("root", "/r1/nav");
  TreeBuilder robot("robot1");
  robot.slot("target", Pose2D{}).slot("pose", Pose2D{});
  robot.channel("/r1/nav", ChannelRole::Server, {"target"}, {"pose"});
  robot.serverRoot("serve", "/r1/nav")
      .sequence("navigate")
      .user("drive", "ScriptedAction", {{"script", "\"RS\""}})
      .script("arrive", "load target; store pose")
      .end();
  Tree client(planner.build(), f.options());
  Tree server(robot.build(), f.options());

  EXPECT_EQ(client.tickOnce(), S::Running);    // goal sent
  EXPECT_TRUE(server.wakeSignal().consume());  // the arrival woke the server
  EXPECT_EQ(server.tickOnce(), S::Running);    // accepted, drive running
  EXPECT_EQ(server.blackboard().get<Pose2D>("target"), (Pose2D{5, 0, 0}));
  EXPECT_EQ(client.tickOnce(), S::Running);  // accepted
  EXPECT_EQ(server.tickOnce(), S::Success);  // drive done, arrive done, replied: the goal's result
  EXPECT_EQ(client.tickOnce(), S::Success);
  EXPECT_EQ(client.blackboard().get<Pose2D>("reached"), (Pose2D{5, 0, 0}));

  // A halted client cancels: the server halts its subtree.
  EXPECT_EQ(client.tickOnce(), S::Running);
  server.tickOnce();
  client.halt();
  server.tickOnce();
  EXPECT_EQ(countersOf(server, "serve/navigate/drive").halts, 1);
  EXPECT_EQ(server.status(server.find("serve/navigate")), S::Idle);
}

// The paper's eq. 3: a robot's root is Fallback(task_server, recovery), so a
// failed goal, reported to the client, also runs the robot's recovery.
TEST(RemoteChannel, AFailedGoalRunsTheRobotsRecovery) {
  LinkedTrees f;
  TreeBuilder planner("planner");
  planner.channel("/r1/nav", ChannelRole::Client, {}, {});
  planner.actionClient("root", "/r1/nav");
  TreeBuilder robot("robot1");
  robot.channel("/r1/nav", ChannelRole::Server, {}, {});
  robot.fallback("root")
      .serverRoot("serve", "/r1/nav")
      .user("drive", "ScriptedAction", {{"script", "\"RF\""}})
      .user("recover", "ScriptedAction", {{"script", "\"RS\""}})
      .end();
  Tree client(planner.build(), f.options());
  Tree server(robot.build(), f.options());

  EXPECT_EQ(client.tickOnce(), S::Running);  // goal sent
  EXPECT_EQ(server.tickOnce(), S::Running);  // accepted, drive running
  EXPECT_EQ(countersOf(server, "root/recover").ticks, 0);
  EXPECT_EQ(server.tickOnce(), S::Running);  // drive failed: Failed sent, recovery started
  EXPECT_EQ(countersOf(server, "root/recover").ticks, 1);
  EXPECT_EQ(client.tickOnce(), S::Failure);  // the planner sees the failure at once
  EXPECT_EQ(server.tickOnce(), S::Success);  // recovery done
  EXPECT_EQ(server.tickOnce(), S::Running);  // serving again, waiting for a goal
}

TEST(RemoteChannel, MalformedGoalsAreRejectedAndReported) {
  EngineFixture f;
  transport::InProcessActionChannel channel;
  ChannelDirectory directory;
  directory.addServer("/r1/nav", channel.server());
  TreeBuilder robot("robot1");
  robot.slot("target", Pose2D{});
  robot.channel("/r1/nav", ChannelRole::Server, {"target"}, {});
  robot.serverRoot("serve", "/r1/nav").alwaysSuccess("work");
  TreeOptions options;
  options.registry = &f.registry;
  options.clock = &f.clock;
  options.channels = &directory;
  options.on_diagnostic = [&](const RuntimeDiagnostic& d) { f.diagnostics.push_back(d); };
  Tree server(robot.build(), options);
  channel.client().send({7, GoalMessageKind::Goal, {Value(1.0)}});
  server.tickOnce();
  ReplyMessage reply;
  ASSERT_TRUE(channel.client().poll(reply));
  EXPECT_EQ(reply.goal_id, 7u);
  EXPECT_EQ(reply.kind, ReplyKind::Rejected);
  ASSERT_EQ(f.diagnostics.size(), 1u);
  EXPECT_NE(f.diagnostics[0].message.find("slot 'target' holds pose"), std::string::npos);
}

}  // namespace
}  // namespace canopy::engine
