// Telemetry over Fast DDS on this test's own domains (170-174).

#include "canopy/sim/telemetry.h"

#include <gtest/gtest.h>

#include <condition_variable>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <mutex>
#include <thread>

#include "canopy/dds/process_participant.h"
#include "canopy/engine/host_context.h"
#include "canopy/engine/registry.h"
#include "canopy/engine/tree.h"
#include "canopy/format/tree_spec.h"
#include "sim_test_support.h"

namespace canopy::sim {
namespace {

using namespace std::chrono_literals;

/// Collects samples and lets the test wait for a condition on them.
struct Inbox {
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<RobotState> samples;
  void add(const RobotState& s) {
    std::lock_guard lock(mutex);
    samples.push_back(s);
    cv.notify_all();
  }
  template <class Pred>
  bool waitFor(Pred pred, std::chrono::seconds timeout = 30s) {
    std::unique_lock lock(mutex);
    return cv.wait_for(lock, timeout, [&] { return pred(samples); });
  }
};

template <class F>
bool eventually(F f, std::chrono::seconds timeout = 30s) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (f()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return f();
}

TEST(Telemetry, EveryFieldArrivesOnTheRobotsTopic) {
  EXPECT_EQ(telemetryTopic(), "/sim_state");
  const TelemetryOptions options{170, "telemetry_test", "", 0.0};
  Inbox inbox;
  TelemetryListener listener(options, [&](const RobotState& s) { inbox.add(s); });
  TelemetryPublisher r1(options, "r1");
  ASSERT_TRUE(eventually([&] { return r1.matchedReaders() == 1; }));
  RobotState s;
  s.robot = "r1";
  s.sim_time_ns = 123456789;
  s.x = 1.5;
  s.y = -2.25;
  s.yaw = 0.5;
  s.v = 0.3;
  s.w = -0.1;
  s.radius = 0.2;
  s.battery = 0.75;
  s.charging = true;
  s.has_goal = true;
  s.goal_x = 9;
  s.goal_y = 5;
  s.goal_yaw = 3.14;
  s.nav_state = NavState::BackingUp;
  s.distance = 12.5;
  s.goals_reached = 3;
  s.event_seq = 7;
  s.last_event = "docked";
  r1.publish(s);
  ASSERT_TRUE(inbox.waitFor([](const auto& v) { return !v.empty(); }));
  const RobotState got = inbox.samples.front();
  EXPECT_EQ(got.robot, "r1");
  EXPECT_EQ(got.sim_time_ns, 123456789);
  EXPECT_EQ(got.x, 1.5);
  EXPECT_EQ(got.y, -2.25);
  EXPECT_EQ(got.yaw, 0.5);
  EXPECT_EQ(got.v, 0.3);
  EXPECT_EQ(got.w, -0.1);
  EXPECT_EQ(got.radius, 0.2);
  EXPECT_EQ(got.battery, 0.75);
  EXPECT_TRUE(got.charging);
  EXPECT_TRUE(got.has_goal);
  EXPECT_EQ(got.goal_x, 9);
  EXPECT_EQ(got.goal_y, 5);
  EXPECT_EQ(got.goal_yaw, 3.14);
  EXPECT_EQ(got.nav_state, NavState::BackingUp);
  EXPECT_EQ(got.distance, 12.5);
  EXPECT_EQ(got.goals_reached, 3u);
  EXPECT_EQ(got.event_seq, 7u);
  EXPECT_EQ(got.last_event, "docked");
  // Another partition does not hear it.
  Inbox other;
  TelemetryListener elsewhere({170, "another", "", 0.0},
                              [&](const RobotState& x) { other.add(x); });
  r1.publish(s);
  ASSERT_TRUE(inbox.waitFor([](const auto& v) { return v.size() >= 2; }));
  std::this_thread::sleep_for(200ms);
  EXPECT_TRUE(other.samples.empty());
}

TEST(Telemetry, ARobotCountsAsInItsCellUntilItIsWellPastTheEdge) {
  TelemetryOptions o;
  o.cell_size = 4.0;
  o.hysteresis = 0.5;
  EXPECT_EQ(telemetryCellAt(o, 1.0, 1.0), (TelemetryCell{0, 0}));
  EXPECT_EQ(telemetryCellAt(o, -0.1, 9.0), (TelemetryCell{-1, 2}));
  // Coming from cell (0, 0): 0.4 m past its edge still counts as in it, 0.6 m does not.
  EXPECT_EQ(telemetryCellAt(o, 4.4, 1.0, TelemetryCell{0, 0}), (TelemetryCell{0, 0}));
  EXPECT_EQ(telemetryCellAt(o, 4.6, 1.0, TelemetryCell{0, 0}), (TelemetryCell{1, 0}));
  EXPECT_EQ(telemetryCellAt(o, 3.6, 1.0, TelemetryCell{1, 0}), (TelemetryCell{1, 0}));
  EXPECT_EQ(telemetryPartition({0, "fleet", "", 4.0}, {-1, 2}), "fleet/sim/-1,2");
  EXPECT_EQ(telemetryPartition({0, "", "", 0.0}, {3, 3}), "sim");
  o.cell_size = 0;
  EXPECT_EQ(telemetryCellAt(o, 100.0, -50.0), (TelemetryCell{0, 0}));
}

/// A robot-like sample at (x, y), stamped with a fresh time so each one is new.
RobotState at(const std::string& robot, double x, double y) {
  static std::int64_t t = 0;
  RobotState s;
  s.robot = robot;
  s.sim_time_ns = ++t;
  s.x = x;
  s.y = y;
  return s;
}

bool heard(Inbox& inbox, const std::string& robot) {
  std::lock_guard lock(inbox.mutex);
  return std::any_of(inbox.samples.begin(), inbox.samples.end(),
                     [&](const RobotState& s) { return s.robot == robot; });
}

TEST(Telemetry, ARobotHearsTheRobotsInTheCellsAroundItAndTheLauncherHearsAll) {
  TelemetryOptions options{172, "regions", "", 4.0};
  Inbox robot, launcher;
  // A robot at (1, 1): cell (0, 0); it hears cells -1..1 in both directions.
  TelemetryListener near(
      options, [&](const RobotState& s) { robot.add(s); }, 1.0, 1.0);
  TelemetryListener all(options, [&](const RobotState& s) { launcher.add(s); });
  TelemetryPublisher beside(options, "beside"), far(options, "far");
  // The first sample places each publisher in its cell.
  beside.publish(at("beside", 5.0, 1.0));  // cell (1, 0): a neighbour
  far.publish(at("far", 10.0, 1.0));       // cell (2, 0): not a neighbour
  EXPECT_EQ(beside.cell(), (TelemetryCell{1, 0}));
  EXPECT_EQ(far.cell(), (TelemetryCell{2, 0}));
  ASSERT_TRUE(eventually([&] {
    beside.publish(at("beside", 5.0, 1.0));
    far.publish(at("far", 10.0, 1.0));
    return heard(robot, "beside") && heard(launcher, "beside") && heard(launcher, "far");
  }));
  std::this_thread::sleep_for(300ms);
  EXPECT_FALSE(heard(robot, "far")) << "a robot two cells away is not heard";
  EXPECT_EQ(far.matchedReaders(), 1) << "only the launcher listens to cell (2, 0)";

  // `far` drives into cell (1, 0): the robot hears it from then on.
  ASSERT_TRUE(eventually([&] {
    far.publish(at("far", 6.0, 1.0));
    return heard(robot, "far");
  }));
  // The robot drives to (13, 1), cell (3, 0): `beside` (cell (1, 0)) is out of its hearing.
  near.listenAround(13.0, 1.0);
  ASSERT_TRUE(eventually([&] { return beside.matchedReaders() == 1; }));
  {
    std::lock_guard lock(robot.mutex);
    robot.samples.clear();
  }
  beside.publish(at("beside", 5.0, 1.0));
  far.publish(at("far", 10.0, 1.0));  // back in cell (2, 0), which the robot now hears
  ASSERT_TRUE(eventually([&] { return heard(robot, "far"); }));
  EXPECT_FALSE(heard(robot, "beside"));
}

TEST(Telemetry, APublisherAndAListenerOfOneProcessShareOneParticipant) {
  auto* factory = eprosima::fastdds::dds::DomainParticipantFactory::get_instance();
  ASSERT_TRUE(factory->lookup_participants(173).empty());
  {
    TelemetryOptions options{173, "shared", "", 4.0};
    TelemetryPublisher publisher(options, "r1");
    TelemetryListener listener(
        options, [](const RobotState&) {}, 1.0, 1.0);
    TelemetryListener another(options, [](const RobotState&) {});
    EXPECT_EQ(factory->lookup_participants(173).size(), 1u);
  }
  EXPECT_TRUE(factory->lookup_participants(173).empty()) << "deleted with its last user";
}

TEST(Telemetry, RunsOnTheAgentsParticipantWhenTheProcessHasOne) {
  auto* factory = eprosima::fastdds::dds::DomainParticipantFactory::get_instance();
  dds::ParticipantOptions agent_options;
  agent_options.domain_id = 174;
  agent_options.partition = "agent";
  auto agent = std::make_shared<dds::DdsParticipant>(agent_options);
  dds::setProcessParticipant(agent);
  {
    TelemetryOptions options{174, "agent", "", 4.0};
    Inbox inbox;
    TelemetryListener listener(options, [&](const RobotState& s) { inbox.add(s); });
    TelemetryPublisher publisher(options, "r1");
    EXPECT_EQ(factory->lookup_participants(174).size(), 1u) << "no participant of its own";
    ASSERT_TRUE(eventually([&] {
      publisher.publish(at("r1", 1.0, 1.0));
      return heard(inbox, "r1");
    }));
  }
  dds::setProcessParticipant(nullptr);
  EXPECT_EQ(factory->lookup_participants(174).size(), 1u) << "the agent's outlives telemetry";
  agent.reset();
  EXPECT_TRUE(factory->lookup_participants(174).empty());
}

TEST(Telemetry, ThePluginPublishesAndSeesTheOtherRobots) {
  // r1's agent-like process: the plugin's host with telemetry on and the stepping thread on a
  // fast scaled clock; r2 is a bare publisher parked on r1's goal.
  engine::ScaledClock clock(std::chrono::steady_clock::now(), 4.0);
  engine::HostContext context;
  context.host = "r1";
  context.kind = "robot";
  context.domain_id = 171;
  context.partition = "plugin_test";
  context.clock = &clock;
  context.settings["sim.world"] = test::sourcePath("examples/maps/lab.world.yaml");
  engine::setHostContext(context);
  engine::NodeRegistry registry;
  registry.loadPlugin(CANOPY_NAV_SIM_PLUGIN);

  const TelemetryOptions options{171, "plugin_test", "", 4.0};
  Inbox inbox;
  TelemetryListener listener(options, [&](const RobotState& s) {
    if (s.robot == "r1") inbox.add(s);
  });
  TelemetryPublisher r2(options, "r2");

  format::TreeBuilder b("r1");
  b.opaqueSlot("path", "Path");
  b.sequence("root")
      .user("plan", "ComputePathToPose", {{"goal", "(9.0, 1.0, 0.0)"}, {"path", "$path"}})
      .user("follow", "FollowPath", {{"path", "$path"}})
      .end();
  engine::TreeOptions tree_options;
  tree_options.registry = &registry;
  tree_options.clock = &clock;
  engine::Tree tree(b.build(), tree_options);
  ASSERT_TRUE(eventually([&] { return r2.matchedReaders() == 1; }));
  // Telemetry flows with no node ticked: the stepping thread runs the world.
  ASSERT_TRUE(inbox.waitFor([](const auto& v) { return v.size() >= 3; }));
  EXPECT_EQ(inbox.samples.back().robot, "r1");

  RobotState parked;
  parked.robot = "r2";
  parked.radius = 0.2;
  parked.x = 9.0;
  parked.y = 1.0;
  format::NodeStatus status = format::NodeStatus::Running;
  const auto end = std::chrono::steady_clock::now() + 30s;
  while (status == format::NodeStatus::Running && std::chrono::steady_clock::now() < end) {
    parked.sim_time_ns = clock.now().count();
    r2.publish(parked);
    status = tree.tickOnce();
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_EQ(status, format::NodeStatus::Failure);  // blocked by r2 for 3 s
  std::lock_guard lock(inbox.mutex);
  double closest = 1e9;
  bool blocked_seen = false;
  for (const RobotState& s : inbox.samples) {
    closest = std::min(closest, std::hypot(s.x - 9.0, s.y - 1.0));
    blocked_seen = blocked_seen || s.nav_state == NavState::Blocked;
  }
  EXPECT_GE(closest, 0.4);
  EXPECT_TRUE(blocked_seen);
  EXPECT_EQ(inbox.samples.back().last_event, "follow_failed blocked");
  tree.halt();
  engine::setHostContext({});
}

}  // namespace
}  // namespace canopy::sim
