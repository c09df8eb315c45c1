#pragma once

/// Regulated pure pursuit: steers toward a lookahead point on the path, slows for curvature and
/// near the goal, turns in place when the path is behind. It reports when it has arrived, and
/// the simulator decides blocking (costmap) and off-path timeouts with the distances it gives.

#include <Eigen/Core>
#include <vector>

#include "canopy/sim/diff_drive.h"

namespace canopy::sim {

struct FollowerParams {
  double lookahead = 0.4;          ///< Metres.
  double goal_tolerance = 0.1;     ///< Metres.
  double rotate_threshold = 0.9;   ///< Turn in place when the heading error exceeds this (rad).
  double slowdown_distance = 0.6;  ///< Metres before the goal where speed ramps down.
};

struct FollowCommand {
  double v = 0.0;
  double w = 0.0;
  bool arrived = false;
  double cross_track = 0.0;  ///< Distance from the robot to the path.
};

class PathFollower {
 public:
  PathFollower(std::vector<Eigen::Vector2d> path, DriveLimits limits, FollowerParams params = {});
  const std::vector<Eigen::Vector2d>& path() const { return path_; }
  /// The command for the current state; advances the follower's progress along the path.
  FollowCommand command(const DriveState& state);
  /// The path's points from the robot's progress up to `distance` metres further along.
  std::vector<Eigen::Vector2d> ahead(const Eigen::Vector2d& from, double distance) const;
  /// The rest of the path from the point `distance` metres ahead of the robot's progress; empty
  /// when the path ends before.
  std::vector<Eigen::Vector2d> beyond(const Eigen::Vector2d& from, double distance) const;

 private:
  /// `from` projected onto the current segment: where the robot's progress along the path is.
  Eigen::Vector2d progressPoint(const Eigen::Vector2d& from) const;

  std::vector<Eigen::Vector2d> path_;
  DriveLimits limits_;
  FollowerParams params_;
  std::size_t segment_ = 0;  ///< Index of the segment the robot is nearest to.
};

}  // namespace canopy::sim
