#include "canopy/sim/diff_drive.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace canopy::sim {

double wrapAngle(double a) {
  a = std::fmod(a + std::numbers::pi, 2.0 * std::numbers::pi);
  if (a <= 0.0) a += 2.0 * std::numbers::pi;
  return a - std::numbers::pi;
}

Eigen::Vector2d DiffDrive::limitedVelocity(const DriveState& state, double v, double w,
                                           double dt) const {
  v = std::clamp(v, -0.5 * limits_.max_speed, limits_.max_speed);
  w = std::clamp(w, -limits_.max_turn_rate, limits_.max_turn_rate);
  const double dv = limits_.max_accel * dt, dw = limits_.max_turn_accel * dt;
  return {std::clamp(v, state.v - dv, state.v + dv), std::clamp(w, state.w - dw, state.w + dw)};
}

Eigen::Vector3d DiffDrive::integrate(const Eigen::Vector3d& pose, double v, double w, double dt) {
  const double yaw = pose.z();
  Eigen::Vector3d next = pose;
  if (std::abs(w) < 1e-9) {
    next.x() += v * dt * std::cos(yaw);
    next.y() += v * dt * std::sin(yaw);
  } else {
    // An exact arc of radius v/w.
    const double r = v / w, yaw2 = yaw + w * dt;
    next.x() += r * (std::sin(yaw2) - std::sin(yaw));
    next.y() -= r * (std::cos(yaw2) - std::cos(yaw));
  }
  next.z() = wrapAngle(yaw + w * dt);
  return next;
}

DriveState DiffDrive::step(const DriveState& state, double v, double w, double dt) const {
  const Eigen::Vector2d vw = limitedVelocity(state, v, w, dt);
  DriveState next;
  next.v = vw.x();
  next.w = vw.y();
  next.pose = integrate(state.pose, next.v, next.w, dt);
  return next;
}

}  // namespace canopy::sim
