#pragma once

/// Reads the transition logs of a run (`canopy agent --log`, engine/transition_log.h) against
/// the hosts' trees from the bundle, and tells what the report needs in the program's own terms:
/// which recoveries ran on each robot, what triggered them and what they did, and when the
/// planner's action clients failed. Node ids in a log are the tree's pre-order indices, so the
/// TreeSpec gives each record its node's kind and leaf type.

#include <cstdint>
#include <string>
#include <vector>

#include "canopy/engine/transition_log.h"
#include "canopy/format/tree_spec.h"

namespace canopy::sim_launcher {

/// One run of a recovery: the robot's recovery tree (the second child of its root
/// `Fallback(task_server, recovery)`), or the recovery branch of a `recovery` node inside a task.
struct RecoveryRun {
  std::string robot;
  std::string kind;     ///< "recovery tree" or "task recovery".
  std::string node;     ///< The recovery node's path.
  double start = 0;     ///< Simulated seconds.
  double end = -1;      ///< -1 while still running when the log ends.
  std::string trigger;  ///< The leaf whose result set it off, e.g. "ComputePathToPose FAILURE".
  std::vector<std::string> actions;  ///< Leaves run, in order: "ClearCostmap(map=global)".
  std::string result;                ///< SUCCESS / FAILURE / RUNNING.
  /// Task recoveries: the first child ran again afterwards ("planning retried"), and its result.
  bool retried = false;
  std::string retry_result;
  std::vector<double> action_times;  ///< When each of `actions` started (simulated seconds).
};

/// One distinct action of a recovery run: how often it started and over what time.
struct ActionSummary {
  std::string action;
  int count = 0;
  double first = 0;  ///< Its first start (simulated seconds; 0 without action_times).
  double last = 0;   ///< Its last start.
};

/// What a recovery did, each action once in the order of its first start: a reactive
/// condition re-run every tick is one entry with its count, not one per tick.
std::vector<ActionSummary> summarizeActions(const RecoveryRun& run);
/// "GoalUpdated ×100 (5.0 s), Wait(5s), BackUp()": the count and the time from the first to
/// the last start of an action that ran more than once (the time only if it is known).
std::string actionSummaryText(const RecoveryRun& run);

/// A planner action client that failed: the robot's server failed, rejected, or was lost.
struct ClientFailure {
  std::string robot;  ///< The channel's robot (`/r2/navigate` -> r2).
  std::string channel;
  std::string node;
  double start = 0;  ///< When the failed goal was sent.
  double t = 0;      ///< When the client returned FAILURE.
};

/// A node whose runs are recoveries: the robot's recovery tree (the second child of its root
/// `Fallback(task_server, recovery)`) or the second child of a `recovery` node. A run starts
/// when the node leaves IDLE (isRecoveryStart); `trigger_root` is the subtree whose failing
/// leaf set it off.
struct RecoveryNode {
  std::uint32_t node = 0;
  std::uint32_t trigger_root = 0;
  std::string kind;                       ///< "recovery tree" or "task recovery".
  std::uint32_t retry_node = UINT32_MAX;  ///< Task recoveries: the child tried again after.
};
std::vector<RecoveryNode> recoveryNodes(const format::TreeSpec& tree);
bool isRecoveryStart(const RecoveryNode& recovery, const engine::TraceRecord& record);
/// Whether the record is an action client failing (the planner's client of a channel).
bool isClientFailure(const format::TreeSpec& tree, const engine::TraceRecord& record);
/// The robot a channel name belongs to: `/r2/navigate` -> r2.
std::string channelRobot(const std::string& channel);

/// A leaf's display text: the user type with its constant ports, "ClearCostmap(map=global)".
std::string leafText(const format::NodeSpec& node);

/// The recoveries in one robot's logs (several files when the agent was restarted; each is the
/// same tree). Throws std::runtime_error when a log does not match the tree.
std::vector<RecoveryRun> analyzeRobotRecoveries(const std::string& robot,
                                                const format::TreeSpec& tree,
                                                const std::vector<std::string>& logs);

/// Failures of the planner's action clients.
std::vector<ClientFailure> analyzeClientFailures(const format::TreeSpec& tree,
                                                 const std::string& log);

}  // namespace canopy::sim_launcher
