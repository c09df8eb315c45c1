// LiveState: what DDS delivers becomes the page's "state" message (docs/monitor.md).

#include "canopy/monitor/live_state.h"

#include <gtest/gtest.h>

namespace canopy::monitor {
namespace {

using namespace std::chrono_literals;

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
  state.addTree({"r1", 1, 1'000'000'000, 0, "RFI"}, now);
  state.addTree({"r1", 2, 1'500'000'000, 3, "RFR"}, now);
  state.addTree({"r1", 3, 1'600'000'000, 0, "RR"}, now);  // not this bundle's tree: ignored
  state.addTree({"nobody", 1, 0, 0, "R"}, now);           // not this fleet's host: ignored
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
  state.addTree({"r1", 1, 0, 0, "RFI"}, now);
  state.expire(now + 400ms);
  EXPECT_EQ(state.state()["trees"]["r1"]["alive"], true);
  state.expire(now + 600ms);
  const nlohmann::json s = state.state();
  EXPECT_EQ(s["trees"]["r1"]["alive"], false);
  EXPECT_EQ(s["trees"]["r1"]["status"], "III");
  EXPECT_EQ(s["events"].back()["event"], "left (its tree telemetry went silent)");
  state.addTree({"r1", 1, 0, 0, "RFI"}, now + 700ms);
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

}  // namespace
}  // namespace canopy::monitor
