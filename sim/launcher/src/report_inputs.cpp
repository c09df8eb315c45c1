#include "canopy/sim_launcher/report_inputs.h"

#include <algorithm>
#include <exception>
#include <filesystem>

#include "canopy/sim_launcher/trace_analysis.h"

namespace canopy::sim_launcher {

TelemetrySample toSample(const sim::RobotState& s) {
  TelemetrySample t;
  t.robot = s.robot;
  t.sim_time_ns = s.sim_time_ns;
  t.x = s.x, t.y = s.y, t.yaw = s.yaw;
  t.radius = s.radius;
  t.battery = s.battery;
  t.charging = s.charging;
  t.has_goal = s.has_goal;
  t.goal_x = s.goal_x, t.goal_y = s.goal_y;
  t.nav_state = sim::toString(s.nav_state);
  t.distance = s.distance;
  t.event_seq = s.event_seq;
  t.last_event = s.last_event;
  for (const sim::RecentEvent& e : s.recent_events)
    t.recent_events.emplace_back(e.sim_time_ns, e.text);
  return t;
}

ReportMap toReportMap(const sim::OccupancyGrid& grid) {
  ReportMap m;
  m.width = grid.width();
  m.height = grid.height();
  m.resolution = grid.resolution();
  m.origin_x = grid.origin().x();
  m.origin_y = grid.origin().y();
  m.blocked.reserve(grid.values().size());
  for (std::int8_t v : grid.values()) m.blocked.push_back(v != sim::kFree);
  return m;
}

std::vector<ReportObstacle> toReportObstacles(const sim::Scenario& scenario) {
  std::vector<ReportObstacle> out;
  for (const sim::ScenarioEvent& e : scenario.events) {
    if (e.type != sim::ScenarioEvent::Type::ObstacleAdd) continue;
    const sim::Obstacle& o = e.obstacle;
    ReportObstacle r;
    r.id = o.id;
    r.disc = o.shape == sim::Obstacle::Shape::Disc;
    r.min_x = o.min.x(), r.min_y = o.min.y(), r.max_x = o.max.x(), r.max_y = o.max.y();
    r.cx = o.center.x(), r.cy = o.center.y(), r.radius = o.radius;
    out.push_back(r);
  }
  return out;
}

std::vector<format::Pose2D> patrolGoals(const format::TreeSpec& planner) {
  for (const format::SlotSpec& slot : planner.blackboard.slots) {
    if (slot.name != "goals") continue;
    if (const auto* poses = slot.initial.get<std::vector<format::Pose2D>>()) return *poses;
  }
  return {};
}

void addRunAnalysis(RunReportInput& in, const sim::WorldConfig& world,
                    const std::vector<HostLogs>& hosts, std::vector<std::string>& warnings) {
  for (const RobotRecord& r : in.records) {
    const sim::RobotConfig& config = world.robot(r.name);
    in.robots.push_back({r.name, config.radius, {config.dock.x, config.dock.y, config.dock.yaw}});
  }
  for (const HostLogs& h : hosts) {
    std::vector<std::string> logs;
    for (const std::string& l : h.logs) {
      if (std::filesystem::exists(l)) logs.push_back(l);
    }
    try {
      if (h.planner && !logs.empty()) {
        in.client_failures = analyzeClientFailures(*h.tree, logs.front());
      } else if (!h.planner) {
        std::vector<RecoveryRun> runs = analyzeRobotRecoveries(h.host, *h.tree, logs);
        in.recoveries.insert(in.recoveries.end(), runs.begin(), runs.end());
      }
    } catch (const std::exception& e) {
      warnings.emplace_back(e.what());
    }
  }
  std::stable_sort(in.recoveries.begin(), in.recoveries.end(),
                   [](const RecoveryRun& a, const RecoveryRun& b) { return a.start < b.start; });
}

}  // namespace canopy::sim_launcher
