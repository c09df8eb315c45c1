#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "canopy/sim/battery.h"
#include "canopy/sim/diff_drive.h"
#include "canopy/sim/path_follower.h"

namespace canopy::sim {
namespace {

TEST(DiffDrive, RespectsSpeedAndAccelerationLimits) {
  DriveLimits limits;
  limits.max_speed = 0.5;
  limits.max_accel = 1.0;
  limits.max_turn_rate = 2.0;
  limits.max_turn_accel = 4.0;
  const DiffDrive drive(limits);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> cmd(-5.0, 5.0);
  DriveState s;
  const double dt = 0.01;
  for (int i = 0; i < 5000; ++i) {
    const DriveState next = drive.step(s, cmd(rng), cmd(rng), dt);
    EXPECT_LE(next.v, limits.max_speed + 1e-12);
    EXPECT_GE(next.v, -0.5 * limits.max_speed - 1e-12);
    EXPECT_LE(std::abs(next.w), limits.max_turn_rate + 1e-12);
    EXPECT_LE(std::abs(next.v - s.v), limits.max_accel * dt + 1e-12);
    EXPECT_LE(std::abs(next.w - s.w), limits.max_turn_accel * dt + 1e-12);
    // The pose moves by at most the distance the speed allows.
    EXPECT_LE((next.pose.head<2>() - s.pose.head<2>()).norm(), std::abs(next.v) * dt + 1e-12);
    s = next;
  }
}

TEST(DiffDrive, IntegratesArcsExactly) {
  // A full circle at v = 1, w = 1 (radius 1) in many steps comes back to the start.
  Eigen::Vector3d pose(0.0, 0.0, 0.0);
  const int steps = 1000;
  const double dt = 2.0 * std::numbers::pi / steps;
  for (int i = 0; i < steps; ++i) {
    pose = DiffDrive::integrate(pose, 1.0, 1.0, dt);
    EXPECT_NEAR(std::hypot(pose.x(), pose.y() - 1.0), 1.0, 1e-9);
  }
  EXPECT_NEAR(pose.x(), 0.0, 1e-9);
  EXPECT_NEAR(pose.y(), 0.0, 1e-9);
  EXPECT_NEAR(wrapAngle(3.0 * std::numbers::pi), std::numbers::pi, 1e-12);
  EXPECT_NEAR(wrapAngle(-3.5 * std::numbers::pi), 0.5 * std::numbers::pi, 1e-12);
}

TEST(Battery, DrainsWithDistanceAndTimeAndChargesDocked) {
  BatteryConfig config;
  config.level = 0.5;
  config.drain_per_metre = 0.01;
  config.drain_per_second = 0.001;
  config.charge_per_second = 0.05;
  Battery b(config);
  b.update(10.0, 10.0, false);  // 10 m in 10 s
  EXPECT_NEAR(b.level(), 0.5 - 0.1 - 0.01, 1e-12);
  EXPECT_FALSE(b.charging());
  b.update(0.0, 2.0, true);
  EXPECT_NEAR(b.level(), 0.39 + 2 * (0.05 - 0.001), 1e-12);
  EXPECT_TRUE(b.charging());
  for (int i = 0; i < 100; ++i) b.update(0.0, 1.0, true);
  EXPECT_DOUBLE_EQ(b.level(), 1.0);
  for (int i = 0; i < 100; ++i) b.update(10.0, 1.0, false);
  EXPECT_DOUBLE_EQ(b.level(), 0.0);
  b.setLevel(0.3);
  EXPECT_DOUBLE_EQ(b.level(), 0.3);
}

/// Runs the follower on the drive until it arrives or `seconds` pass; returns the state.
DriveState followFor(PathFollower& follower, const DiffDrive& drive, DriveState s, double seconds,
                     bool* arrived, double* worst_cross_track) {
  *arrived = false;
  *worst_cross_track = 0.0;
  for (double t = 0; t < seconds; t += 0.01) {
    const FollowCommand cmd = follower.command(s);
    *worst_cross_track = std::max(*worst_cross_track, cmd.cross_track);
    if (cmd.arrived) {
      *arrived = true;
      break;
    }
    s = drive.step(s, cmd.v, cmd.w, 0.01);
  }
  return s;
}

TEST(PathFollower, ReachesTheGoalOfAnLShapedPathStayingClose) {
  const DriveLimits limits;
  const DiffDrive drive(limits);
  PathFollower follower({{0.0, 0.0}, {3.0, 0.0}, {3.0, 2.0}}, limits);
  DriveState s;
  bool arrived = false;
  double worst = 0.0;
  s = followFor(follower, drive, s, 30.0, &arrived, &worst);
  EXPECT_TRUE(arrived);
  EXPECT_LT((s.pose.head<2>() - Eigen::Vector2d(3.0, 2.0)).norm(), 0.1 + 1e-9);
  EXPECT_LT(worst, 0.2);  // the corner is cut by less than the planner's clearance + radius
}

TEST(PathFollower, TurnsAroundWhenThePathIsBehind) {
  const DriveLimits limits;
  const DiffDrive drive(limits);
  PathFollower follower({{0.0, 0.0}, {-2.0, 0.0}}, limits);
  DriveState s;
  const FollowCommand first = follower.command(s);
  EXPECT_EQ(first.v, 0.0);  // turns in place first
  EXPECT_NE(first.w, 0.0);
  bool arrived = false;
  double worst = 0.0;
  followFor(follower, drive, s, 30.0, &arrived, &worst);
  EXPECT_TRUE(arrived);
}

}  // namespace
}  // namespace canopy::sim
