#pragma once

/// What both runners of a fleet program (`canopy sim` over DDS, `canopy test` in process) turn
/// into a run report the same way: a simulator's state as a telemetry sample, the map and the
/// scenario's obstacles for the picture, the patrol's goals, and the transition logs' analysis.

#include <map>
#include <string>
#include <vector>

#include "canopy/format/tree_spec.h"
#include "canopy/sim/robot_state.h"
#include "canopy/sim/scenario.h"
#include "canopy/sim/world.h"
#include "canopy/sim_launcher/fleet_monitor.h"
#include "canopy/sim_launcher/run_report.h"

namespace canopy::sim_launcher {

TelemetrySample toSample(const sim::RobotState& state);
ReportMap toReportMap(const sim::OccupancyGrid& grid);
std::vector<ReportObstacle> toReportObstacles(const sim::Scenario& scenario);
/// The patrol's goals: the planner's `goals` constant (a Pose2D[] slot of its blackboard).
std::vector<format::Pose2D> patrolGoals(const format::TreeSpec& planner);

/// One host's transition logs (one per life) and its tree, for the report.
struct HostLogs {
  std::string host;
  bool planner = false;
  const format::TreeSpec* tree = nullptr;
  std::vector<std::string> logs;
};
/// Fills the report's robots (from the world), recoveries and client failures (from the logs;
/// a log that does not read is a warning in `warnings`).
void addRunAnalysis(RunReportInput& in, const sim::WorldConfig& world,
                    const std::vector<HostLogs>& hosts, std::vector<std::string>& warnings);

}  // namespace canopy::sim_launcher
