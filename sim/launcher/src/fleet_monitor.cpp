#include "canopy/sim_launcher/fleet_monitor.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace canopy::sim_launcher {
namespace {

constexpr double kTrajectoryStep = 0.02;     // metres between kept trajectory points
constexpr double kTrajectoryInterval = 1.0;  // ... or simulated seconds, when standing still

double seconds(std::int64_t ns) {
  return static_cast<double>(ns) * 1e-9;
}

}  // namespace

bool parseGoalReached(const std::string& event, double& x, double& y) {
  return std::sscanf(event.c_str(), "goal_reached (%lf, %lf)", &x, &y) == 2;
}

FleetMonitor::FleetMonitor(std::vector<std::string> robots, std::vector<format::Pose2D> goals,
                           double goal_tolerance)
    : order_(std::move(robots)), goals_(std::move(goals)), tolerance_(goal_tolerance) {
  for (const std::string& name : order_) robots_[name].name = name;
}

int FleetMonitor::goalAt(double x, double y) const {
  int best = -1;
  double best_distance = tolerance_;
  for (std::size_t i = 0; i < goals_.size(); ++i) {
    const double d = std::hypot(goals_[i].x - x, goals_[i].y - y);
    if (d <= best_distance) {
      best = static_cast<int>(i);
      best_distance = d;
    }
  }
  return best;
}

void FleetMonitor::addVisit(RobotRecord& r, double t, double x, double y) {
  const int goal = goalAt(x, y);
  r.visits.push_back({t, goal, x, y});
  if (goal < 0 || goals_.empty()) return;
  if (std::find(r.lap_progress.begin(), r.lap_progress.end(), goal) == r.lap_progress.end()) {
    r.lap_progress.push_back(goal);
  }
  if (r.lap_progress.size() == goals_.size()) {
    ++r.laps;
    r.lap_progress.clear();
  }
}

void FleetMonitor::add(const TelemetrySample& s, double received) {
  std::lock_guard lock(mutex_);
  const auto it = robots_.find(s.robot);
  if (it == robots_.end()) return;
  RobotRecord& r = it->second;
  const double t = seconds(s.sim_time_ns);
  if (!std::isnan(received) && r.seen) {
    const double lag = std::max(0.0, received - t);
    ++r.samples;
    r.lag_sum += lag;
    r.lag_max = std::max(r.lag_max, lag);
  }
  // Samples of one robot can arrive out of order (docs/simulator.md, "Telemetry"): one older
  // than the newest seen says nothing new, and taken as news it repeated an event (a goal
  // reached twice) or, with its shorter odometer, made a new life.
  const bool late = r.seen && !r.restarted &&
                    (s.sim_time_ns < r.last.sim_time_ns ||
                     (s.sim_time_ns == r.last.sim_time_ns && s.event_seq < r.last.event_seq));
  if (late) return;
  // A restarted agent begins again at distance 0 and event 0: a new life.
  const bool new_life = !r.seen || r.restarted || s.distance + 1e-9 < r.last.distance ||
                        (s.event_seq < r.last.event_seq && s.sim_time_ns > r.last.sim_time_ns);
  if (new_life) {
    // An agent started afresh counts from 0; a robot switched on again (in process, or with
    // its odometer kept) carries on counting.
    if (r.seen && s.distance + 1e-9 < r.last.distance) r.distance_before = r.distance;
    ++r.lives;
  }
  // The events since the last sample heard: every one of them when the sample carries them
  // (RobotState::recent_events), so that a sample lost, or a new life met a discovery late,
  // hides none; else the last. An agent started afresh counts its events from 0 again, as its
  // odometer; a robot switched on again in process carries on counting both.
  const bool counts_afresh =
      new_life && (s.distance + 1e-9 < r.last.distance || s.event_seq < r.last.event_seq);
  const std::uint32_t seen_seq = r.seen && !counts_afresh ? r.last.event_seq : 0;
  const std::size_t fresh = s.event_seq > seen_seq ? s.event_seq - seen_seq : 0;
  std::vector<std::pair<std::int64_t, std::string>> arrived;
  if (!s.recent_events.empty()) {
    const std::size_t n = std::min(fresh, s.recent_events.size());
    arrived.assign(s.recent_events.end() - static_cast<long>(n), s.recent_events.end());
  } else if (fresh > 0 && !s.last_event.empty()) {
    arrived.emplace_back(s.sim_time_ns, s.last_event);
  }
  for (const auto& [at_ns, text] : arrived) {
    const double at = seconds(at_ns);
    events_.push_back({at, s.robot, text});
    double x = 0, y = 0;
    if (parseGoalReached(text, x, y)) addVisit(r, at, x, y);
  }
  const bool keep =
      r.trajectory.empty() || new_life ||
      std::hypot(s.x - r.trajectory.back().x, s.y - r.trajectory.back().y) >= kTrajectoryStep ||
      t - r.trajectory.back().t >= kTrajectoryInterval;
  if (keep) r.trajectory.push_back({t, s.x, s.y, r.lives});
  r.distance = r.distance_before + s.distance;
  r.current_goal = s.has_goal ? goalAt(s.goal_x, s.goal_y) : -1;
  if (!std::isnan(received) && !r.seen) {
    const double lag = std::max(0.0, received - t);
    ++r.samples;
    r.lag_sum += lag;
    r.lag_max = std::max(r.lag_max, lag);
  }
  r.last = s;
  r.seen = true;
  r.restarted = false;
}

void FleetMonitor::setPowered(const std::string& robot, bool powered, double t,
                              std::optional<format::Pose2D> where) {
  {
    std::lock_guard lock(mutex_);
    // The planner, too, may be switched off and on; it has no record of a robot's.
    const auto it = robots_.find(robot);
    if (it != robots_.end()) {
      it->second.powered = powered;
      if (powered) it->second.restarted = true;
    }
  }
  std::string text = powered ? "power_on" : "power_off";
  if (where) text += fmt::format(" at ({:.2f}, {:.2f})", where->x, where->y);
  note(robot, t, std::move(text));
}

void FleetMonitor::note(const std::string& robot, double t, std::string text) {
  std::lock_guard lock(mutex_);
  events_.push_back({t, robot, std::move(text)});
}

int FleetMonitor::laps(const std::string& robot) const {
  std::lock_guard lock(mutex_);
  const auto it = robots_.find(robot);
  return it == robots_.end() ? 0 : it->second.laps;
}

int FleetMonitor::minLaps() const {
  std::lock_guard lock(mutex_);
  if (robots_.empty()) return 0;
  int laps = INT32_MAX;
  for (const auto& [name, r] : robots_) laps = std::min(laps, r.laps);
  return laps;
}

bool FleetMonitor::allSeen() const {
  std::lock_guard lock(mutex_);
  return std::all_of(robots_.begin(), robots_.end(), [](const auto& r) { return r.second.seen; });
}

std::vector<RobotRecord> FleetMonitor::snapshot() const {
  std::lock_guard lock(mutex_);
  std::vector<RobotRecord> out;
  out.reserve(order_.size());
  for (const std::string& name : order_) out.push_back(robots_.at(name));
  return out;
}

std::vector<RobotEvent> FleetMonitor::events() const {
  std::lock_guard lock(mutex_);
  std::vector<RobotEvent> out = events_;
  std::stable_sort(out.begin(), out.end(),
                   [](const RobotEvent& a, const RobotEvent& b) { return a.t < b.t; });
  return out;
}

}  // namespace canopy::sim_launcher
