#pragma once

/// One robot's published state (the telemetry sample of `/<robot>/sim_state`, as plain C++).
/// docs/simulator.md describes every field.

#include <cstdint>
#include <string>

namespace canopy::sim {

/// `Off`: the robot is powered off; its body lies where it stopped (docs/simulator.md, "Power").
enum class NavState : std::uint8_t { Idle, Planning, Following, Spinning, BackingUp, Blocked, Off };
const char* toString(NavState state);

struct RobotState {
  std::string robot;
  std::int64_t sim_time_ns = 0;
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;
  double v = 0.0;
  double w = 0.0;
  double radius = 0.0;
  double battery = 0.0;
  bool charging = false;
  bool has_goal = false;
  double goal_x = 0.0;
  double goal_y = 0.0;
  double goal_yaw = 0.0;
  NavState nav_state = NavState::Idle;
  double distance = 0.0;
  std::uint32_t goals_reached = 0;
  std::uint32_t event_seq = 0;
  std::string last_event;
};

}  // namespace canopy::sim
