#pragma once

/// The report folder of one `canopy sim` run: `trajectories.svg` (the map, the goals, the docks,
/// the scenario's obstacles and each robot's path), `events.log`, `summary.json` and
/// `summary.txt` (goals reached per robot and in which order, recoveries and why, the planner's
/// client failures, distances, the closest approach between robots, time). The agents'
/// transition logs and output files are already in the folder; the summary names them.

#include <string>
#include <vector>

#include "canopy/sim_launcher/fleet_monitor.h"
#include "canopy/sim_launcher/trace_analysis.h"

namespace canopy::sim_launcher {

/// The static map, for drawing: cell (0, 0) is the lower-left one.
struct ReportMap {
  int width = 0;
  int height = 0;
  double resolution = 0.05;
  double origin_x = 0, origin_y = 0;
  std::vector<bool> blocked;  ///< width × height, row 0 at the bottom.
};

struct ReportObstacle {
  std::string id;
  bool disc = false;
  double min_x = 0, min_y = 0, max_x = 0, max_y = 0;  ///< Rect.
  double cx = 0, cy = 0, radius = 0;                  ///< Disc.
};

struct ReportRobot {
  std::string name;
  double radius = 0.2;
  format::Pose2D dock;
};

/// The nearest two robots came, from their trajectories.
struct Approach {
  std::string a, b;
  double distance = 0;
  double t = 0;
  double min_allowed = 0;  ///< The sum of their radii.
};

struct ProcessOutcome {
  std::string host;
  std::string exit;               ///< "exit status 0", "killed by Killed", "running".
  std::vector<std::string> logs;  ///< Transition logs, one per life.
  double cpu_seconds = 0;         ///< User + system, over every life.
  long max_rss_kb = 0;            ///< Peak resident memory of any life.
  bool killed_at_stop = false;    ///< Did not exit within the stop timeout after SIGINT.
};

struct RunReportInput {
  std::string program, world, scenario, bundle;
  double speed = 1;
  /// `canopy test`'s in-process run on virtual time: the report says so and names the seed,
  /// and has no wall-clock figures (speed, processes, discovery, lag), so that two runs of one
  /// test give the same bytes.
  bool virtual_time = false;
  std::uint32_t seed = 0;
  int laps_target = 0;
  std::string stop_reason;  ///< "laps", "duration", "interrupted", "planner finished", "error".
  double sim_seconds = 0, wall_seconds = 0;
  std::vector<format::Pose2D> goals;
  ReportMap map;
  std::vector<ReportObstacle> obstacles;
  std::vector<ReportRobot> robots;
  std::vector<RobotRecord> records;  ///< Same order as robots.
  std::vector<RobotEvent> events;
  std::vector<RecoveryRun> recoveries;
  std::vector<ClientFailure> client_failures;
  std::vector<ProcessOutcome> processes;
  std::string discovery;       ///< "multicast" or the discovery server's address.
  double startup_seconds = 0;  ///< Wall clock from the first agent's start to all ready.
};

/// The closest approach of every pair of robots (positions interpolated in time; a robot that
/// is powered off is not on the floor).
std::vector<Approach> closestApproaches(const std::vector<ReportRobot>& robots,
                                        const std::vector<RobotRecord>& records);

/// Whether `visits` (goal indices) follow each other around the goal list without a gap.
bool visitsInOrder(const std::vector<GoalVisit>& visits, std::size_t goal_count);

std::string trajectorySvg(const RunReportInput& input);
std::string summaryJson(const RunReportInput& input);
std::string summaryText(const RunReportInput& input);
std::string eventLog(const RunReportInput& input);

/// Writes the four files into `dir`. Throws std::runtime_error when a file cannot be written.
void writeRunReport(const std::string& dir, const RunReportInput& input);

}  // namespace canopy::sim_launcher
