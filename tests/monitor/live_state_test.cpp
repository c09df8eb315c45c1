// LiveState: what DDS delivers becomes the page's "state" message (docs/monitor.md).

#include "canopy/monitor/live_state.h"

#include <gtest/gtest.h>

namespace canopy::monitor {
namespace {

using namespace std::chrono_literals;

dds::TreeStatusSample sample(std::string host, std::uint64_t seq, std::int64_t time_ns,
                             std::uint32_t transitions, std::string status) {
  dds::TreeStatusSample s;
  s.host = std::move(host);
  s.seq = seq;
  s.time_ns = time_ns;
  s.transitions = transitions;
  s.status = std::move(status);
  return s;
}

/// A planner and one robot whose root is Fallback(task, recovery), as the split makes it.
FleetDescription fleet() {
  FleetDescription f;
  f.manifest.hosts = {{"tpu", "planner", "", format::Duration(100'000'000), "hosts/tpu.tree", ""},
                      {"r1", "robot", "Turtle", format::Duration(50'000'000), "hosts/r1.tree", ""}};
  format::BundleChannel c;
  c.name = "/r1/navigate";
  c.client = "tpu";
  c.server = "r1";
  c.command = {{"goal", format::ValueType{format::BaseType::Pose2D, false}, ""}};
  f.manifest.channels = {c};
  format::TreeBuilder planner("tpu");
  planner.alwaysSuccess("root");
  format::TreeBuilder robot("r1");
  robot.fallback("root").alwaysFailure("task").alwaysSuccess("recover").end();
  f.trees = {planner.build(), robot.build()};
  return f;
}

TEST(LiveState, TreeSamplesBecomeStatusesJoinsAndRecoveries) {
  LiveState state(fleet());
  const auto now = LiveState::Clock::now();
  state.addTree(sample("r1", 1, 1'000'000'000, 0, "RFI"), now);
  state.addTree(sample("r1", 2, 1'500'000'000, 3, "RFR"), now);
  state.addTree(sample("r1", 3, 1'600'000'000, 0, "RR"), now);  // not this bundle's tree: ignored
  state.addTree(sample("nobody", 1, 0, 0, "R"), now);           // not this fleet's host: ignored
  const nlohmann::json s = state.state();
  EXPECT_EQ(s["trees"]["r1"]["status"], "RFR");
  EXPECT_EQ(s["trees"]["r1"]["transitions"], 3);
  EXPECT_FALSE(s["trees"].contains("tpu"));
  EXPECT_DOUBLE_EQ(s["t"].get<double>(), 1.5);
  ASSERT_EQ(s["events"].size(), 2u);
  EXPECT_EQ(s["events"][0]["event"], "joined");
  EXPECT_EQ(s["events"][1]["event"], "recovery tree started");
  EXPECT_FALSE(state.changed());
}

TEST(LiveState, ASilentHostLeavesAndItsTreeShowsIdle) {
  LiveState state(fleet(), 500ms);
  const auto now = LiveState::Clock::now();
  state.addTree(sample("r1", 1, 0, 0, "RFI"), now);
  state.expire(now + 400ms);
  EXPECT_EQ(state.state()["trees"]["r1"]["alive"], true);
  state.expire(now + 600ms);
  const nlohmann::json s = state.state();
  EXPECT_EQ(s["trees"]["r1"]["alive"], false);
  EXPECT_EQ(s["trees"]["r1"]["status"], "III");
  EXPECT_EQ(s["events"].back()["event"], "left (its tree telemetry went silent)");
  state.addTree(sample("r1", 1, 0, 0, "RFI"), now + 700ms);
  EXPECT_EQ(state.state()["events"].back()["event"], "joined again");
}

TEST(LiveState, ChannelsShowTheActionVariableAndFailuresAreEvents) {
  LiveState state(fleet());
  dds::ChannelSample command;
  command.channel = "/r1/navigate";
  command.topic = dds::ChannelSample::Topic::Command;
  command.goal_id = (7ull << 32) | 4;  // session 7, goal 4
  command.values = {format::Value(format::Pose2D{9, 5, 3.14})};
  state.addChannel(command);
  dds::ChannelSample failed;
  failed.channel = "/r1/navigate";
  failed.topic = dds::ChannelSample::Topic::Status;
  failed.goal_id = command.goal_id;
  failed.kind = 4;
  state.addChannel(failed);
  const nlohmann::json s = state.state();
  const nlohmann::json& c = s["channels"]["/r1/navigate"];
  EXPECT_EQ(c["command"]["kind"], "START");
  EXPECT_EQ(c["command"]["goal"], 4);
  EXPECT_EQ(c["command"]["values"]["goal"], nlohmann::json::array({9.0, 5.0, 3.14}));
  EXPECT_EQ(c["status"], "FAILED (goal 4)");
  ASSERT_EQ(s["events"].size(), 1u);
  EXPECT_EQ(s["events"][0]["robot"], "r1");
  EXPECT_EQ(s["events"][0]["event"], "/r1/navigate: goal 4 FAILED");
}

TEST(LiveState, RobotTelemetryGivesPosesAndItsEventsOnce) {
  LiveState state(fleet());
  sim::RobotState r;
  r.robot = "r1";
  r.sim_time_ns = 2'000'000'000;
  r.x = 1.5;
  r.has_goal = true;
  r.goal_x = 9;
  r.goal_y = 1;
  r.battery = 0.5;
  r.event_seq = 1;
  r.last_event = "goal_reached (1.00, 1.00)";
  state.addRobot(r);
  state.addRobot(r);  // the same event again: not a new one
  const nlohmann::json s = state.state();
  EXPECT_DOUBLE_EQ(s["robots"]["r1"]["x"].get<double>(), 1.5);
  EXPECT_EQ(s["robots"]["r1"]["goal"], nlohmann::json::array({9.0, 1.0}));
  EXPECT_EQ(s["events"].size(), 1u);
  EXPECT_EQ(s["events"][0]["event"], "goal_reached (1.00, 1.00)");
}

/// A planner whose main is Sequence(count, ForEach(Sequence(go, check))) over slots n and goal,
/// with an opaque path.
FleetDescription forEachFleet() {
  FleetDescription f;
  f.manifest.hosts = {{"tpu", "planner", "", format::Duration(100'000'000), "hosts/tpu.tree", ""}};
  format::TreeBuilder b("tpu");
  b.slot("n", std::int64_t{0});
  b.slot("goal", format::Pose2D{1, 2, 0.5});
  b.opaqueSlot("path", "Path");
  b.node(format::NodeKind::Sequence, "main");
  b.alwaysSuccess("count");
  b.forEach("each", "Turtle");
  b.node(format::NodeKind::Sequence, "trip");
  b.alwaysSuccess("go");
  b.alwaysSuccess("check");
  b.end();
  b.end();
  b.end();
  f.trees = {b.build()};
  return f;
}

dds::TreeStatusSample treeSample(std::uint64_t seq, std::string status, std::string finished = {}) {
  dds::TreeStatusSample s;
  s.host = "tpu";
  s.seq = seq;
  s.time_ns = static_cast<std::int64_t>(seq) * 100'000'000;
  s.transitions = 1;
  s.status = std::move(status);
  s.finished = std::move(finished);
  return s;
}

TEST(LiveState, ForEachInstancesAreShownAsTheReportShowsThem) {
  LiveState state(forEachFleet());
  dds::TreeStatusSample s = treeSample(1, "RSRIII");
  s.instances = {
      {2, "t1", "RSR", ""}, {2, "t2", "RRI", ""}, {9, "t3", "R", ""}, {2, "t4", "RR", ""}};
  state.addTree(s);
  nlohmann::json tree = state.state()["trees"]["tpu"];
  // The whole tree's letters, the body's at their own indices: one rendering path for both modes.
  ASSERT_EQ(tree["instances"].size(), 2u) << "t3 (no such ForEach) and t4 (wrong size) dropped";
  EXPECT_EQ(tree["instances"][0],
            (nlohmann::json{{"foreach", 2}, {"robot", "t1"}, {"status", "IIIRSR"}}));
  EXPECT_EQ(tree["instances"][1]["robot"], "t2");
  EXPECT_EQ(tree["instances"][1]["status"], "IIIRRI");

  // t2 leaves: the next sample has t1 only.
  s = treeSample(2, "RSRIII");
  s.instances = {{2, "t1", "RSS", ""}};
  state.addTree(s);
  EXPECT_TRUE(state.changed());
  tree = state.state()["trees"]["tpu"];
  ASSERT_EQ(tree["instances"].size(), 1u);
  EXPECT_EQ(tree["instances"][0]["status"], "IIIRSS");
}

TEST(LiveState, FinishedNodesAreShownOnceEvenWhenSamplesComeFasterThanStates) {
  LiveState state(forEachFleet());
  state.addTree(treeSample(1, "RIRIII", "-S----"));
  dds::TreeStatusSample s = treeSample(2, "RIRIII", "F-----");
  s.instances = {{2, "t1", "III", "-S-"}};
  state.addTree(s);
  nlohmann::json tree = state.state()["trees"]["tpu"];
  EXPECT_EQ(tree["finished"], "FS----") << "both samples' finishes, in one state";
  EXPECT_EQ(tree["instances"][0]["finished"], "----S-");
  // Shown once: the next state has none unless a sample brings new ones.
  s.finished.clear();
  s.instances[0].finished.clear();
  s.seq = 3;
  state.addTree(s);
  tree = state.state()["trees"]["tpu"];
  EXPECT_FALSE(tree.contains("finished"));
  EXPECT_FALSE(tree["instances"][0].contains("finished"));
}

TEST(LiveState, SlotValuesAreKeyedBySlotNameAndOpaqueOnesLeftOut) {
  LiveState state(forEachFleet());
  dds::TreeStatusSample s = treeSample(1, "RSRIII");
  state.addTree(s);
  EXPECT_FALSE(state.state()["trees"]["tpu"].contains("values")) << "none published yet";
  s.values = {"3", "(1.0, 2.0, 0.5)", ""};
  s.seq = 2;
  state.addTree(s);
  const nlohmann::json tree = state.state()["trees"]["tpu"];
  EXPECT_EQ(tree["values"], (nlohmann::json{{"n", "3"}, {"goal", "(1.0, 2.0, 0.5)"}}));
  s.values = {"3", "x"};  // not this tree's blackboard: kept out
  s.seq = 3;
  state.addTree(s);
  EXPECT_EQ(state.state()["trees"]["tpu"]["values"]["goal"], "(1.0, 2.0, 0.5)");
}

}  // namespace
}  // namespace canopy::monitor
