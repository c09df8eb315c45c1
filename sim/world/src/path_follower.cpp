#include "canopy/sim/path_follower.h"

#include <algorithm>
#include <cmath>

namespace canopy::sim {

namespace {

/// The point of segment [a, b] nearest to p, as the parameter t in [0, 1].
double project(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
  const Eigen::Vector2d d = b - a;
  const double len2 = d.squaredNorm();
  if (len2 < 1e-18) return 0.0;
  return std::clamp((p - a).dot(d) / len2, 0.0, 1.0);
}

}  // namespace

PathFollower::PathFollower(std::vector<Eigen::Vector2d> path, DriveLimits limits,
                           FollowerParams params)
    : path_(std::move(path)), limits_(limits), params_(params) {
  if (path_.size() == 1) path_.push_back(path_.front());
}

Eigen::Vector2d PathFollower::progressPoint(const Eigen::Vector2d& from) const {
  const Eigen::Vector2d& a = path_[segment_];
  const Eigen::Vector2d& b = path_[segment_ + 1];
  return a + project(a, b, from) * (b - a);
}

std::vector<Eigen::Vector2d> PathFollower::ahead(const Eigen::Vector2d& from,
                                                 double distance) const {
  std::vector<Eigen::Vector2d> out;
  if (path_.size() < 2) return out;
  Eigen::Vector2d cursor = progressPoint(from);
  out.push_back(cursor);
  double left = distance;
  for (std::size_t i = segment_ + 1; i < path_.size() && left > 0.0; ++i) {
    const double len = (path_[i] - cursor).norm();
    if (len >= left) {
      out.push_back(cursor + (path_[i] - cursor) * (left / len));
      break;
    }
    out.push_back(path_[i]);
    left -= len;
    cursor = path_[i];
  }
  return out;
}

std::vector<Eigen::Vector2d> PathFollower::beyond(const Eigen::Vector2d& from,
                                                  double distance) const {
  std::vector<Eigen::Vector2d> out;
  if (path_.size() < 2) return out;
  Eigen::Vector2d cursor = progressPoint(from);
  double left = distance;
  for (std::size_t i = segment_ + 1; i < path_.size(); ++i) {
    const double len = (path_[i] - cursor).norm();
    if (len >= left) {
      out.push_back(cursor + (path_[i] - cursor) * (left / len));
      out.insert(out.end(), path_.begin() + static_cast<std::ptrdiff_t>(i), path_.end());
      return out;
    }
    left -= len;
    cursor = path_[i];
  }
  return out;
}

FollowCommand PathFollower::command(const DriveState& state) {
  FollowCommand cmd;
  if (path_.size() < 2) {
    cmd.arrived = true;
    return cmd;
  }
  const Eigen::Vector2d p = state.pose.head<2>();
  // Progress only moves forward: look for the nearest segment from the current one on, within
  // a short window, so a path that comes back near itself is not skipped.
  double best = std::numeric_limits<double>::infinity();
  std::size_t best_segment = segment_;
  const std::size_t last = std::min(path_.size() - 1, segment_ + 4);
  for (std::size_t i = segment_; i < last; ++i) {
    const Eigen::Vector2d q =
        path_[i] + project(path_[i], path_[i + 1], p) * (path_[i + 1] - path_[i]);
    const double d = (q - p).norm();
    if (d < best - 1e-9) {
      best = d;
      best_segment = i;
    }
  }
  segment_ = best_segment;
  cmd.cross_track = best;

  const Eigen::Vector2d goal = path_.back();
  const double to_goal = (goal - p).norm();
  if (segment_ + 2 == path_.size() && to_goal <= params_.goal_tolerance) {
    cmd.arrived = true;
    return cmd;
  }
  const std::vector<Eigen::Vector2d> look = ahead(p, params_.lookahead);
  const Eigen::Vector2d target = look.back();
  const Eigen::Vector2d rel = target - p;
  const double alpha = wrapAngle(std::atan2(rel.y(), rel.x()) - state.pose.z());
  if (std::abs(alpha) > params_.rotate_threshold) {
    cmd.w = std::clamp(2.0 * alpha, -limits_.max_turn_rate, limits_.max_turn_rate);
    return cmd;
  }
  const double distance = std::max(rel.norm(), 1e-3);
  const double curvature = 2.0 * std::sin(alpha) / distance;
  // Regulated: slower in curves, and never faster than stopping at the goal allows.
  double v = limits_.max_speed / (1.0 + 0.5 * std::abs(curvature));
  v = std::min(v, std::sqrt(2.0 * limits_.max_accel * std::max(0.0, to_goal - 0.02)));
  v = std::min(v, limits_.max_speed * std::max(0.15, to_goal / params_.slowdown_distance));
  double w = v * curvature;
  if (std::abs(w) > limits_.max_turn_rate) {
    v *= limits_.max_turn_rate / std::abs(w);
    w = std::copysign(limits_.max_turn_rate, w);
  }
  cmd.v = v;
  cmd.w = w;
  return cmd;
}

}  // namespace canopy::sim
