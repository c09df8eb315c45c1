#include "canopy/sim/simulator.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "canopy/sim/grid_path.h"

namespace canopy::sim {

namespace {

constexpr std::size_t kFinishedKept = 32;
/// Extra metres kept between this robot and another robot ahead before it stops.
constexpr double kRobotMargin = 0.1;

bool samePose(const Pose& a, const Pose& b) {
  return std::abs(a.x - b.x) < 1e-6 && std::abs(a.y - b.y) < 1e-6 && std::abs(a.yaw - b.yaw) < 1e-6;
}

}  // namespace

Simulator::Simulator(WorldConfig world, const std::string& robot, SimDuration start)
    : world_(std::move(world)),
      config_(world_.robot(robot)),
      drive_(config_.limits),
      start_(start),
      step_ns_(std::llround(world_.step * 1e9)),
      battery_(config_.battery),
      static_costmap_(world_.map, config_.radius + world_.clearance) {
  state_.pose = {config_.start.x, config_.start.y, config_.start.yaw};
  telemetry_steps_ = std::max<std::int64_t>(1, std::llround(world_.telemetry_period / world_.step));
  // A robot (re)started late joins the world as it is: obstacles present, past battery events
  // and power events not replayed.
  present_ = world_.scenario.obstaclesAt(start);
  while (next_event_ < world_.scenario.events.size() &&
         world_.scenario.events[next_event_].at <= start) {
    ++next_event_;
  }
  observeLocked();
  rebuildCostmapsLocked();
}

SimDuration Simulator::now() const {
  std::lock_guard lock(mutex_);
  return nowLocked();
}

void Simulator::advanceTo(SimDuration t) {
  std::unique_lock lock(mutex_);
  while (nowLocked() + SimDuration(step_ns_) <= t) stepLocked();
  flush(lock);
}

void Simulator::setStateSink(std::function<void(const RobotState&)> sink) {
  std::lock_guard sink_lock(sink_mutex_);
  sink_ = std::move(sink);
}

void Simulator::flush(std::unique_lock<std::mutex>& lock) {
  if (outbox_.empty()) return;
  std::vector<RobotState> out;
  out.swap(outbox_);
  lock.unlock();
  std::lock_guard sink_lock(sink_mutex_);
  if (sink_) {
    for (const RobotState& s : out) sink_(s);
  }
}

void Simulator::stepLocked() {
  const double dt = world_.step;
  mergeInboxLocked();
  applyEventsLocked(nowLocked() + SimDuration(step_ns_));
  if (!powered_) {
    ++steps_;
    return;
  }
  observeLocked();
  if (costmaps_dirty_) rebuildCostmapsLocked();
  const Eigen::Vector2d command = motionCommandLocked(dt);
  DriveState next = drive_.step(state_, command.x(), command.y(), dt);
  if (worsensOverlapLocked(next.pose.head<2>())) {
    // The robot would drive into something: it stays where it is (turning is always possible).
    next.pose.head<2>() = state_.pose.head<2>();
    next.v = 0.0;
    if (motion_.kind == Motion::Kind::Follow) motion_.blocked = true;
  }
  const double moved = (next.pose.head<2>() - state_.pose.head<2>()).norm();
  state_ = next;
  distance_ += moved;
  battery_.update(moved, dt, dockedLocked());
  ++steps_;
  if (steps_ % telemetry_steps_ == 0) outbox_.push_back(stateLocked());
}

void Simulator::applyEventsLocked(SimDuration until) {
  const auto& events = world_.scenario.events;
  for (; next_event_ < events.size() && events[next_event_].at <= until; ++next_event_) {
    const ScenarioEvent& e = events[next_event_];
    const auto same = [&](const Obstacle& o) { return o.id == e.obstacle.id; };
    switch (e.type) {
      case ScenarioEvent::Type::ObstacleAdd:
        std::erase_if(present_, same);
        present_.push_back(e.obstacle);
        break;
      case ScenarioEvent::Type::ObstacleRemove:
        // Removed from the world; the costmaps forget it only when cleared.
        std::erase_if(present_, same);
        break;
      case ScenarioEvent::Type::Battery:
        if (e.robot == config_.name) {
          battery_.setLevel(e.level);
          eventLocked(fmt::format("battery {:.2f}", e.level));
        }
        break;
      case ScenarioEvent::Type::PowerOff:
      case ScenarioEvent::Type::PowerOn:
      case ScenarioEvent::Type::Network:
        break;  // the launcher's
    }
  }
}

void Simulator::rebuildCostmapsLocked() {
  global_ = static_costmap_;
  for (const Obstacle& o : seen_global_) global_.add(o);
  local_ = static_costmap_;
  for (const Obstacle& o : seen_local_) local_.add(o);
  costmaps_dirty_ = false;
}

void Simulator::observeLocked() {
  const Eigen::Vector2d p = state_.pose.head<2>();
  for (const Obstacle& o : present_) {
    if (o.distanceTo(p) > world_.sensor_range) continue;
    for (auto* seen : {&seen_global_, &seen_local_}) {
      const auto it =
          std::find_if(seen->begin(), seen->end(), [&](const Obstacle& s) { return s.id == o.id; });
      if (it == seen->end()) {
        seen->push_back(o);
        costmaps_dirty_ = true;
      } else if (it->shape != o.shape || it->min != o.min || it->max != o.max ||
                 it->center != o.center || it->radius != o.radius) {
        *it = o;
        costmaps_dirty_ = true;
      }
    }
  }
}

Eigen::Vector2d Simulator::motionCommandLocked(double dt) {
  switch (motion_.kind) {
    case Motion::Kind::None:
      return {0.0, 0.0};
    case Motion::Kind::Spin: {
      const double left = motion_.spin_left;
      if (std::abs(left) < 0.01) {
        finishMotionLocked(MotionResult::Status::Succeeded, {});
        eventLocked("spin_done");
        return {0.0, 0.0};
      }
      // As fast as still allows stopping at the target angle.
      const double w = std::min(config_.limits.max_turn_rate,
                                std::sqrt(2.0 * config_.limits.max_turn_accel * std::abs(left)));
      const double applied = drive_.limitedVelocity(state_, 0.0, std::copysign(w, left), dt).y();
      motion_.spin_left -= applied * dt;
      if (motion_.spin_left * left < 0.0) motion_.spin_left = 0.0;
      return {0.0, std::copysign(w, left)};
    }
    case Motion::Kind::Follow:
      return followCommandLocked(dt);
  }
  return {0.0, 0.0};
}

Eigen::Vector2d Simulator::followCommandLocked(double dt) {
  PathFollower& follower = *motion_.follower;
  const FollowCommand cmd = follower.command(state_);
  if (cmd.arrived) {
    const Eigen::Vector2d end = follower.path().back();
    if (motion_.to_dock) {
      eventLocked("docked");
    } else {
      ++goals_reached_;
      eventLocked(fmt::format("goal_reached ({:.2f}, {:.2f})", end.x(), end.y()));
    }
    finishMotionLocked(MotionResult::Status::Succeeded, {});
    return {0.0, 0.0};
  }
  const Eigen::Vector2d p = state_.pose.head<2>();
  const std::vector<Eigen::Vector2d> ahead = follower.ahead(p, follow_limits.check_ahead);
  const RobotState* robot = robotAheadLocked(ahead);
  // Meeting head on, the robot whose name sorts first has priority: the other drives round it
  // at once while it waits, instead of both stopping, both failing and both recovering.
  const bool head_on = robot && meetsHeadOnLocked(*robot);
  const bool give_way = head_on && robot->robot < config_.name;
  const bool wait_for_way =
      head_on && !give_way && motion_.waited_for_way < follow_limits.give_way_wait;
  motion_.robot_blocked_for = robot ? motion_.robot_blocked_for + dt : 0.0;
  const double detour_after = give_way ? follow_limits.give_way_after : follow_limits.detour_after;
  if (robot && !wait_for_way && motion_.robot_blocked_for >= detour_after) {
    motion_.robot_blocked_for = 0.0;
    if (detourLocked(*robot)) {
      motion_.blocked_for = 0.0;
      return {0.0, 0.0};
    }
  }
  const bool blocked = motion_.blocked || pathAheadBlockedLocked(ahead) || robot != nullptr;
  motion_.blocked = false;
  if (wait_for_way) {
    motion_.waited_for_way += dt;
  } else {
    motion_.blocked_for = blocked ? motion_.blocked_for + dt : 0.0;
  }
  if (!robot) motion_.waited_for_way = 0.0;
  motion_.off_path_for =
      cmd.cross_track > follow_limits.off_path_distance ? motion_.off_path_for + dt : 0.0;
  if (motion_.blocked_for >= follow_limits.blocked_timeout) {
    finishMotionLocked(MotionResult::Status::Failed, "blocked");
    eventLocked("follow_failed blocked");
    return {0.0, 0.0};
  }
  if (motion_.off_path_for >= follow_limits.off_path_timeout) {
    finishMotionLocked(MotionResult::Status::Failed, "off path");
    eventLocked("follow_failed off path");
    return {0.0, 0.0};
  }
  if (blocked) return {0.0, 0.0};
  return {cmd.v, cmd.w};
}

bool Simulator::pathAheadBlockedLocked(const std::vector<Eigen::Vector2d>& ahead) const {
  for (std::size_t i = 0; i + 1 < ahead.size(); ++i) {
    if (!segmentClear(local_, ahead[i], ahead[i + 1])) return true;
  }
  return false;
}

bool Simulator::detourLocked(const RobotState& blocker) {
  PathFollower& follower = *motion_.follower;
  const Eigen::Vector2d p = state_.pose.head<2>();
  const Eigen::Vector2d q(blocker.x, blocker.y);
  // Rejoin the path past the robot in the way (or at its end, when the path ends sooner).
  const double past = (q - p).norm() + blocker.radius + config_.radius + follow_limits.detour_past;
  std::vector<Eigen::Vector2d> rest = follower.beyond(p, past);
  if (rest.empty()) rest = {follower.path().back()};
  Costmap with_robots = local_;
  for (const RobotState& o : others_) {
    if (!stale(o)) with_robots.addDisc({o.x, o.y}, o.radius + kRobotMargin);
  }
  // No way round when the robot stands where we go, or when we are already too close to it.
  if (with_robots.blockedAt(rest.front()) || with_robots.blockedAt(p)) return false;
  std::vector<Eigen::Vector2d> detour = gridSearch(with_robots, p, rest.front());
  if (detour.empty()) return false;
  detour = shortcut(with_robots, detour);
  detour.insert(detour.end(), rest.begin() + 1, rest.end());
  motion_.follower.emplace(std::move(detour), config_.limits);
  eventLocked(fmt::format("detour round {}", blocker.robot));
  return true;
}

bool Simulator::meetsHeadOnLocked(const RobotState& other) const {
  const bool driving = other.nav_state == NavState::Following ||
                       other.nav_state == NavState::Blocked ||
                       other.nav_state == NavState::BackingUp;
  const Eigen::Vector2d towards_me = state_.pose.head<2>() - Eigen::Vector2d(other.x, other.y);
  return driving && towards_me.dot(Eigen::Vector2d(std::cos(other.yaw), std::sin(other.yaw))) > 0;
}

const RobotState* Simulator::robotAheadLocked(const std::vector<Eigen::Vector2d>& ahead) const {
  const Eigen::Vector2d p = state_.pose.head<2>();
  for (const RobotState& o : others_) {
    if (stale(o)) continue;
    const Eigen::Vector2d q(o.x, o.y);
    const double keep = config_.radius + o.radius + kRobotMargin;
    if ((q - p).norm() > keep + follow_limits.check_ahead) continue;
    // Only a robot in front counts: one behind or beside is not in the way.
    for (std::size_t i = 0; i + 1 < ahead.size(); ++i) {
      const Eigen::Vector2d a = ahead[i], b = ahead[i + 1];
      const Eigen::Vector2d d = b - a;
      const double len2 = d.squaredNorm();
      const double t = len2 > 0 ? std::clamp((q - a).dot(d) / len2, 0.0, 1.0) : 0.0;
      const Eigen::Vector2d nearest = a + t * d;
      if ((nearest - q).norm() < keep && (q - p).dot(b - p) > 0.0) return &o;
    }
  }
  return nullptr;
}

double Simulator::mapClearance(const Eigen::Vector2d& p) const {
  const OccupancyGrid& map = world_.map;
  const double reach = config_.radius + map.resolution();
  const Cell lo = map.cellAt(p - Eigen::Vector2d::Constant(reach));
  const Cell hi = map.cellAt(p + Eigen::Vector2d::Constant(reach));
  double best = reach;
  for (int y = lo.y; y <= hi.y; ++y) {
    for (int x = lo.x; x <= hi.x; ++x) {
      if (map.isFree({x, y})) continue;
      const Eigen::Vector2d cell_lo = map.origin() + map.resolution() * Eigen::Vector2d(x, y);
      const Eigen::Vector2d cell_hi = cell_lo + Eigen::Vector2d::Constant(map.resolution());
      const Eigen::Vector2d nearest = p.cwiseMax(cell_lo).cwiseMin(cell_hi);
      best = std::min(best, (nearest - p).norm());
    }
  }
  return best - config_.radius;
}

bool Simulator::worsensOverlapLocked(const Eigen::Vector2d& next) const {
  const Eigen::Vector2d p = state_.pose.head<2>();
  if ((next - p).squaredNorm() == 0.0) return false;
  const auto worse = [](double now, double after) { return after < 0.0 && after < now; };
  if (worse(mapClearance(p), mapClearance(next))) return true;
  for (const Obstacle& o : present_) {
    if (worse(o.distanceTo(p) - config_.radius, o.distanceTo(next) - config_.radius)) return true;
  }
  for (const RobotState& o : others_) {
    if (stale(o)) continue;
    const Eigen::Vector2d q(o.x, o.y);
    const double r = config_.radius + o.radius;
    if (worse((q - p).norm() - r, (q - next).norm() - r)) return true;
  }
  return false;
}

bool Simulator::stale(const RobotState& other) const {
  const double age = static_cast<double>(nowLocked().count() - other.sim_time_ns) * 1e-9;
  return age > world_.stale_after;
}

RobotState Simulator::state() const {
  std::lock_guard lock(mutex_);
  return stateLocked();
}

RobotState Simulator::stateLocked() const {
  RobotState s;
  s.robot = config_.name;
  s.sim_time_ns = nowLocked().count();
  s.x = state_.pose.x();
  s.y = state_.pose.y();
  s.yaw = state_.pose.z();
  s.v = state_.v;
  s.w = state_.w;
  s.radius = config_.radius;
  s.battery = battery_.level();
  s.charging = battery_.charging();
  if (goal_) {
    s.has_goal = true;
    s.goal_x = goal_->x;
    s.goal_y = goal_->y;
    s.goal_yaw = goal_->yaw;
  }
  if (planning_) {
    s.nav_state = NavState::Planning;
  } else if (motion_.kind == Motion::Kind::Spin) {
    s.nav_state = NavState::Spinning;
  } else if (motion_.kind == Motion::Kind::Follow) {
    s.nav_state = motion_.to_dock           ? NavState::BackingUp
                  : motion_.blocked_for > 0 ? NavState::Blocked
                                            : NavState::Following;
  }
  s.distance = distance_;
  if (!powered_) s.nav_state = NavState::Off;
  s.goals_reached = goals_reached_;
  s.event_seq = event_seq_;
  s.last_event = last_event_;
  s.recent_events = recent_events_;
  return s;
}

void Simulator::eventLocked(std::string text) {
  ++event_seq_;
  last_event_ = std::move(text);
  if (recent_events_.size() == kRecentEvents) recent_events_.erase(recent_events_.begin());
  recent_events_.push_back({nowLocked().count(), last_event_});
  outbox_.push_back(stateLocked());
}

PlanResult Simulator::plan(const Pose& goal, bool record_goal) {
  Costmap costmap;
  Eigen::Vector2d from;
  PlanOptions options;
  {
    std::unique_lock lock(mutex_);
    if (record_goal) goal_ = goal;
    planning_ = true;
    costmap = global_;
    from = state_.pose.head<2>();
    options.seed = world_.seed + 7919u * plans_++;
    options.time_limit = world_.planning_time;
    options.max_iterations = world_.planning_iterations;
    outbox_.push_back(stateLocked());
    flush(lock);
  }
  PlanResult result = planPath(costmap, from, goal.position(), options);
  std::unique_lock lock(mutex_);
  planning_ = false;
  if (result.ok) {
    eventLocked(fmt::format("planned ({:.2f}, {:.2f})", goal.x, goal.y));
  } else {
    eventLocked(fmt::format("plan_failed goal ({:.2f}, {:.2f}) {}", goal.x, goal.y, result.error));
  }
  flush(lock);
  return result;
}

bool Simulator::goalDiffers(const Pose& goal) const {
  std::lock_guard lock(mutex_);
  return goal_ && !samePose(*goal_, goal);
}

std::uint64_t Simulator::startMotionLocked(Motion motion) {
  if (motion_.kind != Motion::Kind::None) {
    finishMotionLocked(MotionResult::Status::Failed, "preempted");
  }
  motion.id = next_motion_id_++;
  motion.result.status = MotionResult::Status::Running;
  motion_ = std::move(motion);
  return motion_.id;
}

std::uint64_t Simulator::follow(std::vector<Eigen::Vector2d> path, bool to_dock) {
  std::lock_guard lock(mutex_);
  Motion m;
  m.kind = Motion::Kind::Follow;
  m.follower.emplace(std::move(path), config_.limits);
  m.to_dock = to_dock;
  return startMotionLocked(std::move(m));
}

std::uint64_t Simulator::spin(double angle) {
  std::lock_guard lock(mutex_);
  Motion m;
  m.kind = Motion::Kind::Spin;
  m.spin_left = angle;
  return startMotionLocked(std::move(m));
}

void Simulator::setPowered(bool on) {
  std::unique_lock lock(mutex_);
  if (powered_ == on) return;
  if (!on) {
    if (motion_.kind != Motion::Kind::None) {
      finishMotionLocked(MotionResult::Status::Failed, "power off");
    }
    state_.v = 0.0;
    state_.w = 0.0;
    outbox_.clear();
    powered_ = false;
    return;
  }
  powered_ = true;
  // The runner's event log says `power_on at (x, y)`; the simulator adds no second one.
  flush(lock);
}

bool Simulator::powered() const {
  std::lock_guard lock(mutex_);
  return powered_;
}

void Simulator::restore(const Pose& pose, double battery) {
  std::lock_guard lock(mutex_);
  state_.pose = {pose.x, pose.y, pose.yaw};
  battery_.setLevel(battery);
  observeLocked();
  rebuildCostmapsLocked();
}

namespace {
std::string bodyId(const std::string& robot) {
  return "robot:" + robot;
}
}  // namespace

void Simulator::setBodyLocked(const RobotState& body) {
  std::erase_if(others_, [&](const RobotState& o) { return o.robot == body.robot; });
  std::erase_if(bodies_, [&](const RobotState& b) { return b.robot == body.robot; });
  bodies_.push_back(body);
  Obstacle o;
  o.id = bodyId(body.robot);
  o.shape = Obstacle::Shape::Disc;
  o.center = {body.x, body.y};
  o.radius = body.radius;
  std::erase_if(present_, [&](const Obstacle& p) { return p.id == o.id; });
  present_.push_back(std::move(o));
}

void Simulator::removeBodyLocked(const std::string& robot) {
  std::erase_if(bodies_, [&](const RobotState& b) { return b.robot == robot; });
  const std::string id = bodyId(robot);
  // Gone from the world; the costmaps forget it when cleared, as a removed obstacle.
  std::erase_if(present_, [&](const Obstacle& o) { return o.id == id; });
}

void Simulator::halt(std::uint64_t id) {
  std::lock_guard lock(mutex_);
  if (motion_.kind != Motion::Kind::None && motion_.id == id) {
    finishMotionLocked(MotionResult::Status::Failed, "halted");
  }
}

void Simulator::finishMotionLocked(MotionResult::Status status, std::string reason) {
  motion_.result.status = status;
  motion_.result.reason = std::move(reason);
  finished_.emplace_back(motion_.id, motion_.result);
  if (finished_.size() > kFinishedKept) finished_.erase(finished_.begin());
  motion_ = Motion{};
}

MotionResult Simulator::motion(std::uint64_t id) const {
  std::lock_guard lock(mutex_);
  if (motion_.kind != Motion::Kind::None && motion_.id == id) return motion_.result;
  for (auto it = finished_.rbegin(); it != finished_.rend(); ++it) {
    if (it->first == id) return it->second;
  }
  return {};
}

std::optional<CostmapKind> Simulator::costmapKind(std::string_view name) {
  if (name == "global") return CostmapKind::Global;
  if (name == "local") return CostmapKind::Local;
  if (name == "all") return CostmapKind::All;
  return std::nullopt;
}

void Simulator::clearCostmap(CostmapKind which) {
  std::unique_lock lock(mutex_);
  if (which != CostmapKind::Local) seen_global_.clear();
  if (which != CostmapKind::Global) seen_local_.clear();
  // What is still within range is seen again at once, as a real sensor would.
  observeLocked();
  rebuildCostmapsLocked();
  const char* names[] = {"global", "local", "all"};
  eventLocked(fmt::format("costmap_cleared {}", names[static_cast<int>(which)]));
  flush(lock);
}

void Simulator::updateOther(const RobotState& other) {
  if (other.robot == config_.name) return;
  std::lock_guard lock(inbox_mutex_);
  inbox_.push_back(other);
}

void Simulator::mergeInboxLocked() {
  std::vector<RobotState> arrived;
  {
    std::lock_guard lock(inbox_mutex_);
    arrived.swap(inbox_);
  }
  for (const RobotState& other : arrived) {
    const auto body = std::find_if(bodies_.begin(), bodies_.end(),
                                   [&](const RobotState& b) { return b.robot == other.robot; });
    // Samples of a robot may come from its agent and, while it is off, from the world (the
    // launcher): the newer one says whether it is a body or a robot.
    if (body != bodies_.end() && other.sim_time_ns < body->sim_time_ns) continue;
    if (other.nav_state == NavState::Off) {
      setBodyLocked(other);
      continue;
    }
    if (body != bodies_.end()) removeBodyLocked(other.robot);
    const auto it = std::find_if(others_.begin(), others_.end(),
                                 [&](const RobotState& o) { return o.robot == other.robot; });
    if (it == others_.end()) {
      others_.push_back(other);
    } else if (other.sim_time_ns >= it->sim_time_ns) {
      *it = other;
    }
  }
}

double Simulator::battery() const {
  std::lock_guard lock(mutex_);
  return battery_.level();
}

bool Simulator::docked() const {
  std::lock_guard lock(mutex_);
  return dockedLocked();
}

bool Simulator::dockedLocked() const {
  return (state_.pose.head<2>() - config_.dock.position()).norm() <= config_.battery.dock_tolerance;
}

Pose Simulator::pose() const {
  std::lock_guard lock(mutex_);
  return {state_.pose.x(), state_.pose.y(), state_.pose.z()};
}

Costmap Simulator::globalCostmap() const {
  std::lock_guard lock(mutex_);
  return global_;
}

Costmap Simulator::localCostmap() const {
  std::lock_guard lock(mutex_);
  return local_;
}

}  // namespace canopy::sim
