#include "canopy/sim/simulator.h"

#include <gtest/gtest.h>

#include <numbers>

#include "sim_test_support.h"

namespace canopy::sim {
namespace {

using namespace std::chrono_literals;
using Status = MotionResult::Status;

WorldConfig labWorld(const std::string& scenario = {}) {
  WorldConfig w = loadWorld(test::sourcePath("examples/maps/lab.world.yaml"));
  if (!scenario.empty()) w.scenario = parseScenario(scenario, "scenario");
  return w;
}

/// Advances in steps of `chunk` until motion `id` ends or `limit` passes; checks on every chunk
/// that the robot never overlaps `avoid` (when given).
Status runMotion(Simulator& sim, std::uint64_t id, SimDuration limit, SimDuration chunk = 100ms,
                 const Obstacle* avoid = nullptr) {
  const SimDuration end = sim.now() + limit;
  while (sim.now() < end) {
    sim.advanceTo(sim.now() + chunk);
    if (avoid) {
      EXPECT_GE(avoid->distanceTo(sim.pose().position()), sim.config().radius - 1e-9);
    }
    const Status s = sim.motion(id).status;
    if (s != Status::Running) return s;
  }
  return Status::Running;
}

TEST(Simulator, PlansAndDrivesAlongThePatrolEdge) {
  Simulator sim(labWorld(), "r1");
  const PlanResult plan = sim.plan({9.0, 1.0, 0.0});
  ASSERT_TRUE(plan.ok) << plan.error;
  const double battery = sim.battery();
  const auto id = sim.follow(plan.points);
  EXPECT_EQ(sim.state().nav_state, NavState::Following);
  EXPECT_EQ(runMotion(sim, id, 60s), Status::Succeeded);
  const RobotState s = sim.state();
  EXPECT_LT(std::hypot(s.x - 9.0, s.y - 1.0), 0.11);
  EXPECT_EQ(s.goals_reached, 1u);
  EXPECT_NEAR(s.distance, 8.0, 0.3);
  EXPECT_TRUE(s.has_goal);
  EXPECT_EQ(s.last_event, "goal_reached (9.00, 1.00)");
  const double seconds = static_cast<double>(s.sim_time_ns) * 1e-9;
  EXPECT_GT(seconds, 16.0);  // 8 m at 0.5 m/s at best
  EXPECT_NEAR(sim.battery(), battery - 0.002 * s.distance - 0.0005 * seconds, 1e-6);
}

TEST(Simulator, SameOutcomeWhateverTheChunksOfTime) {
  Simulator a(labWorld(), "r2"), b(labWorld(), "r2");
  const PlanResult plan = a.plan({1.0, 5.0, 0.0});
  ASSERT_TRUE(plan.ok);
  EXPECT_EQ(plan.points, b.plan({1.0, 5.0, 0.0}).points);
  const auto ia = a.follow(plan.points), ib = b.follow(plan.points);
  runMotion(a, ia, 12s, 10ms);
  runMotion(b, ib, 12s, 370ms);
  b.advanceTo(a.now());
  a.advanceTo(b.now());
  EXPECT_EQ(a.now(), b.now());
  EXPECT_EQ(a.state().x, b.state().x);
  EXPECT_EQ(a.state().y, b.state().y);
  EXPECT_EQ(a.state().yaw, b.state().yaw);
}

TEST(Simulator, FailsWhenBlockedAndNeverTouchesTheObstacle) {
  const std::string scenario =
      "events: [ { at: 2, type: obstacle_add, id: wall, shape: rect, min: [4.8, 0.1], "
      "max: [5.2, 1.6] } ]";
  Simulator sim(labWorld(scenario), "r1");
  const PlanResult plan = sim.plan({9.0, 1.0, 0.0});
  ASSERT_TRUE(plan.ok);
  Obstacle wall = sim.world().scenario.events[0].obstacle;
  const auto id = sim.follow(plan.points);
  EXPECT_EQ(runMotion(sim, id, 40s, 100ms, &wall), Status::Failed);
  EXPECT_EQ(sim.motion(id).reason, "blocked");
  EXPECT_EQ(sim.state().last_event, "follow_failed blocked");
  EXPECT_LT(sim.pose().x, 4.8 - sim.config().radius);
  // Seen now: the next plan goes round it.
  const PlanResult around = sim.plan({9.0, 1.0, 0.0});
  ASSERT_TRUE(around.ok) << around.error;
  EXPECT_TRUE(test::blockedCellsOnPath(sim.globalCostmap(), around.points).empty());
  EXPECT_EQ(runMotion(sim, sim.follow(around.points), 60s, 100ms, &wall), Status::Succeeded);
}

TEST(Simulator, ObservedObstaclesStayUntilCleared) {
  // A box on the goal from the start, removed at t = 30 s; the sensor sees 2 m.
  const std::string scenario =
      "events:\n"
      "  - { at: 0, type: obstacle_add, id: box, shape: rect, min: [8.7, 0.7], max: [9.3, 1.3] }\n"
      "  - { at: 30, type: obstacle_remove, id: box }\n";
  Simulator sim(labWorld(scenario), "r1");
  const PlanResult first = sim.plan({9.0, 1.0, 0.0});
  ASSERT_TRUE(first.ok) << "not seen yet from 8 m away";
  EXPECT_EQ(runMotion(sim, sim.follow(first.points), 40s), Status::Failed);
  EXPECT_EQ(sim.plan({9.0, 1.0, 0.0}).error, "goal blocked");
  sim.clearCostmap(CostmapKind::Global);  // still there and in range: seen again at once
  EXPECT_EQ(sim.plan({9.0, 1.0, 0.0}).error, "goal blocked");
  sim.advanceTo(31s);  // removed from the world, but remembered
  EXPECT_EQ(sim.plan({9.0, 1.0, 0.0}).error, "goal blocked");
  sim.clearCostmap(CostmapKind::Local);  // the wrong one
  EXPECT_EQ(sim.plan({9.0, 1.0, 0.0}).error, "goal blocked");
  EXPECT_EQ(sim.state().last_event, "plan_failed goal (9.00, 1.00) goal blocked");
  sim.clearCostmap(CostmapKind::Global);
  EXPECT_EQ(sim.state().last_event, "costmap_cleared global");
  EXPECT_TRUE(sim.plan({9.0, 1.0, 0.0}).ok);
  EXPECT_FALSE(Simulator::costmapKind("everything"));
  EXPECT_EQ(Simulator::costmapKind("all"), CostmapKind::All);
}

TEST(Simulator, FailsWhenOffThePathTooLong) {
  Simulator sim(labWorld(), "r1");
  const auto id = sim.follow({{1.0, 4.0}, {1.0, 5.0}});  // starts 3 m away
  EXPECT_EQ(runMotion(sim, id, 20s), Status::Failed);
  EXPECT_EQ(sim.motion(id).reason, "off path");
  EXPECT_GE(sim.now(), 3s);
}

TEST(Simulator, SpinsByTheAngleWithinTheTurnLimits) {
  Simulator sim(labWorld(), "r1");
  const auto id = sim.spin(std::numbers::pi);
  double worst = 0.0;
  while (sim.motion(id).status == Status::Running && sim.now() < 10s) {
    sim.advanceTo(sim.now() + 10ms);
    worst = std::max(worst, std::abs(sim.state().w));
    EXPECT_EQ(sim.state().v, 0.0);
  }
  EXPECT_EQ(sim.motion(id).status, Status::Succeeded);
  EXPECT_LE(worst, sim.config().limits.max_turn_rate + 1e-12);
  sim.advanceTo(sim.now() + 2s);  // settles
  EXPECT_NEAR(std::abs(sim.pose().yaw), std::numbers::pi, 0.05);
  const auto halted = sim.spin(10.0);
  sim.advanceTo(sim.now() + 500ms);
  sim.halt(halted);
  EXPECT_EQ(sim.motion(halted).reason, "halted");
}

TEST(Simulator, BatteryEventsAndChargingAtTheDock) {
  Simulator sim(labWorld("events: [ { at: 1, type: battery, robot: r1, level: 0.1 }, "
                         "{ at: 1, type: battery, robot: r2, level: 0.9 } ]"),
                "r1");
  sim.advanceTo(1500ms);
  EXPECT_NEAR(sim.battery(), 0.1, 0.001);
  EXPECT_EQ(sim.state().last_event, "battery 0.10");
  const PlanResult to_dock = sim.plan(sim.config().dock, false);
  ASSERT_TRUE(to_dock.ok);
  EXPECT_FALSE(sim.state().has_goal);  // a plan to the dock is not a goal
  const auto id = sim.follow(to_dock.points, true);
  EXPECT_EQ(sim.state().nav_state, NavState::BackingUp);
  EXPECT_EQ(runMotion(sim, id, 20s), Status::Succeeded);
  EXPECT_EQ(sim.state().last_event, "docked");
  EXPECT_TRUE(sim.docked());
  const double docked_level = sim.battery();
  sim.advanceTo(sim.now() + 10s);
  EXPECT_NEAR(sim.battery(), docked_level + 10 * (0.02 - 0.0005), 1e-4);  // it still rolls a few mm
  EXPECT_TRUE(sim.state().charging);
}

/// Follows to (9, 1) with r2 parked at `parked`, republished every 100 ms; returns the outcome
/// and checks the robots never come closer than their radii.
Status followPastParkedRobot(Simulator& sim, const Eigen::Vector2d& parked, double* closest) {
  const PlanResult plan = sim.plan({9.0, 1.0, 0.0});
  EXPECT_TRUE(plan.ok);
  RobotState other;
  other.robot = "r2";
  other.radius = 0.2;
  other.x = parked.x();
  other.y = parked.y();
  const auto id = sim.follow(plan.points);
  *closest = 1e9;
  for (int i = 0; i < 600 && sim.motion(id).status == Status::Running; ++i) {
    other.sim_time_ns = sim.now().count();
    sim.updateOther(other);
    sim.advanceTo(sim.now() + 100ms);
    *closest = std::min(*closest, (sim.pose().position() - parked).norm());
  }
  return sim.motion(id).status;
}

TEST(Simulator, DrivesRoundARobotParkedOnItsPath) {
  Simulator sim(labWorld(), "r1");
  double closest = 0.0;
  EXPECT_EQ(followPastParkedRobot(sim, {4.0, 1.0}, &closest), Status::Succeeded);
  EXPECT_GE(closest, 0.4);
  EXPECT_EQ(sim.state().goals_reached, 1u);
}

TEST(Simulator, FailsBehindARobotParkedOnItsGoal) {
  Simulator sim(labWorld(), "r1");
  double closest = 0.0;
  EXPECT_EQ(followPastParkedRobot(sim, {9.0, 1.0}, &closest), Status::Failed);
  EXPECT_GE(closest, 0.4);
  EXPECT_EQ(sim.state().last_event, "follow_failed blocked");
  // r2 gone quiet: forgotten after stale_after, and the way is free.
  sim.advanceTo(sim.now() + SimDuration(std::llround(sim.world().stale_after * 1e9)));
  const auto again = sim.follow(sim.plan({9.0, 1.0, 0.0}).points);
  EXPECT_EQ(runMotion(sim, again, 60s), Status::Succeeded);
}

/// Two robots of one world, each told of the other's state every 100 ms as telemetry would.
struct Meeting {
  double seconds = 0;    ///< Simulated time until both arrived (or the limit).
  double closest = 1e9;  ///< Nearest the two centres came.
  Status a = Status::Running, b = Status::Running;
};

Meeting meet(Simulator& a, const Pose& a_goal, Simulator& b, const Pose& b_goal,
             SimDuration limit = 120s) {
  const auto ia = a.follow(a.plan(a_goal).points);
  const auto ib = b.follow(b.plan(b_goal).points);
  Meeting m;
  const SimDuration start = a.now();
  while (a.now() - start < limit) {
    a.updateOther(b.state());
    b.updateOther(a.state());
    a.advanceTo(a.now() + 100ms);
    b.advanceTo(b.now() + 100ms);
    m.closest = std::min(m.closest, (a.pose().position() - b.pose().position()).norm());
    m.a = a.motion(ia).status;
    m.b = b.motion(ib).status;
    if (m.a != Status::Running && m.b != Status::Running) break;
  }
  m.seconds = std::chrono::duration<double>(a.now() - start).count();
  return m;
}

TEST(Simulator, TwoRobotsHeadOnPassEachOtherTheLowerPriorityOneGivingWay) {
  // r1 drives (1, 1) -> (9, 1) and r2 the other way along the same line. Without priorities
  // both stopped nose to nose, neither could drive round the other (too close by then), and
  // both failed "blocked" after 12.9 s; now r2 (its name sorts later) drives round r1 as soon as
  // they meet while r1 waits, and both arrive (8 m at 0.5 m/s alone: 16 s).
  Simulator r1(labWorld(), "r1"), r2(labWorld(), "r2");
  const Meeting m = meet(r1, {9.0, 1.0, 0.0}, r2, {1.0, 1.0, 0.0});
  EXPECT_EQ(m.a, Status::Succeeded);
  EXPECT_EQ(m.b, Status::Succeeded);
  EXPECT_GE(m.closest, 0.4);
  EXPECT_LT(m.seconds, 30.0);
  EXPECT_LT(r1.state().distance, 8.2) << "r1 kept to its line";
  EXPECT_GT(r2.state().distance, 8.2) << "r2 went round r1";
}

TEST(Simulator, PublishesEveryTelemetryPeriodAndEveryEvent) {
  Simulator sim(labWorld(), "r3");
  std::vector<RobotState> samples;
  sim.setStateSink([&](const RobotState& s) { samples.push_back(s); });
  sim.advanceTo(1s);
  EXPECT_EQ(samples.size(), 10u);
  EXPECT_EQ(samples.back().sim_time_ns, 1'000'000'000);
  EXPECT_EQ(samples.back().robot, "r3");
  sim.clearCostmap(CostmapKind::All);
  ASSERT_EQ(samples.size(), 11u);
  EXPECT_EQ(samples.back().last_event, "costmap_cleared all");
  EXPECT_EQ(samples.back().event_seq, 1u);
}

TEST(Simulator, ARestartedRobotJoinsTheWorldAsItIsNow) {
  const std::string scenario =
      "events:\n"
      "  - { at: 1, type: obstacle_add, id: a, shape: disc, center: [9, 1], radius: 0.3 }\n"
      "  - { at: 2, type: obstacle_add, id: b, shape: disc, center: [2, 1], radius: 0.3 }\n"
      "  - { at: 3, type: obstacle_remove, id: b }\n"
      "  - { at: 4, type: battery, robot: r2, level: 0.2 }\n";
  Simulator sim(labWorld(scenario), "r2", 10s);
  EXPECT_EQ(sim.now(), 10s);
  EXPECT_DOUBLE_EQ(sim.battery(), 1.0);                     // past battery events are not replayed
  EXPECT_TRUE(sim.globalCostmap().blockedAt({9.0, 1.3}));   // a: present and in range
  EXPECT_FALSE(sim.globalCostmap().blockedAt({2.0, 1.0}));  // b: removed before the start
}

}  // namespace
}  // namespace canopy::sim
