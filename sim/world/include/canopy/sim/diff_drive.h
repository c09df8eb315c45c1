#pragma once

/// A differential-drive base: a commanded (v, w) is limited to the speeds and accelerations of
/// DriveLimits, then integrated exactly over a step (an arc, or a line when w = 0).

#include <Eigen/Core>

#include "canopy/sim/world.h"

namespace canopy::sim {

struct DriveState {
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();  ///< x, y, yaw (yaw in (-pi, pi]).
  double v = 0.0;                                  ///< m/s.
  double w = 0.0;                                  ///< rad/s.
};

class DiffDrive {
 public:
  explicit DiffDrive(DriveLimits limits) : limits_(limits) {}
  const DriveLimits& limits() const { return limits_; }

  /// The velocities reached after `dt` when commanding (v, w) from `state`.
  Eigen::Vector2d limitedVelocity(const DriveState& state, double v, double w, double dt) const;
  /// The state after `dt` seconds of commanding (v, w).
  DriveState step(const DriveState& state, double v, double w, double dt) const;
  /// The pose after moving at (v, w) for dt (no limits applied).
  static Eigen::Vector3d integrate(const Eigen::Vector3d& pose, double v, double w, double dt);

 private:
  DriveLimits limits_;
};

/// Wraps an angle to (-pi, pi].
double wrapAngle(double a);

}  // namespace canopy::sim
