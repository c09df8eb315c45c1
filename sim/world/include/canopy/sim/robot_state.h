#pragma once

/// One robot's published state (the telemetry sample of `/<robot>/sim_state`, as plain C++).
/// docs/simulator.md describes every field.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace canopy::sim {

/// `Off`: the robot is powered off; its body lies where it stopped (docs/simulator.md, "Power").
enum class NavState : std::uint8_t { Idle, Planning, Following, Spinning, BackingUp, Blocked, Off };
const char* toString(NavState state);

/// One of a robot's recent events: its simulated time and its text (`goal_reached (9.00, 1.00)`).
struct RecentEvent {
  std::int64_t sim_time_ns = 0;
  std::string text;
  friend bool operator==(const RecentEvent&, const RecentEvent&) = default;
};

/// How many of its latest events a state carries: a reader that meets the robot late (a new
/// life discovered a few seconds after it started) or loses a sample still sees each of them.
inline constexpr std::size_t kRecentEvents = 3;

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
  std::uint32_t event_seq = 0;  ///< How many events this life has had; the last is last_event.
  std::string last_event;
  /// The last kRecentEvents events, oldest first, the last of them last_event (the events
  /// event_seq - size + 1 ... event_seq).
  std::vector<RecentEvent> recent_events;
};

}  // namespace canopy::sim
