#pragma once

/// One simulated robot in its world: the robot's base, battery and costmaps, the scenario's
/// obstacles, and the other robots as last published. Time advances only through advanceTo(t),
/// in fixed steps of the world's `step` of simulated time, so the outcome depends on simulated
/// time alone, not on how fast the machine runs it. Navigation nodes start motions (follow a
/// path, spin) and poll their result; planning runs outside the simulator's lock.
///
/// Thread-safe: a stepping thread, the ticking thread, planner workers and the DDS listener may
/// call it at once.

#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "canopy/sim/battery.h"
#include "canopy/sim/costmap.h"
#include "canopy/sim/diff_drive.h"
#include "canopy/sim/global_planner.h"
#include "canopy/sim/path_follower.h"
#include "canopy/sim/robot_state.h"
#include "canopy/sim/world.h"

namespace canopy::sim {

using SimDuration = std::chrono::nanoseconds;

enum class CostmapKind { Global, Local, All };

/// A motion's outcome as the node polling it sees it.
struct MotionResult {
  enum class Status { Running, Succeeded, Failed, Unknown };
  Status status = Status::Unknown;
  std::string reason;  ///< Failed: "blocked", "off path", "halted", ...
};

/// How long FollowPath tolerates trouble before it fails.
struct FollowLimits {
  double blocked_timeout = 3.0;    ///< Simulated seconds stopped in front of an obstacle.
  double off_path_distance = 0.5;  ///< Metres.
  double off_path_timeout = 3.0;   ///< Simulated seconds.
  double check_ahead = 0.6;        ///< Metres of path ahead checked against the local costmap.
  /// Simulated seconds stopped behind another robot before driving round it (when a way round
  /// exists on the local costmap with the robots in it); tried again at this interval.
  double detour_after = 1.0;
  double detour_past = 1.0;  ///< Metres beyond the blocking robot where the detour rejoins.
  /// Two robots driving at each other: the one whose name sorts later gives way (drives round
  /// the other) after this many simulated seconds stopped, and the other one waits for it.
  double give_way_after = 0.1;
  /// How long the robot with priority waits for the other to give way before its blocked
  /// timeout starts running (so a robot that cannot give way does not hold it for ever).
  double give_way_wait = 6.0;
};

class Simulator {
 public:
  /// `robot` must be one of the world's robots (throws WorldError). The robot starts at its
  /// start pose at time `start` and applies the scenario's events up to then.
  Simulator(WorldConfig world, const std::string& robot, SimDuration start = SimDuration{0});

  const WorldConfig& world() const { return world_; }
  const RobotConfig& config() const { return config_; }

  SimDuration now() const;
  /// Steps until simulated time reaches `t` (no-op if already there).
  void advanceTo(SimDuration t);

  RobotState state() const;
  /// Called (outside the state lock, on the thread that advanced time) with the state every
  /// telemetry period and after every event. Two threads advancing time at once may deliver
  /// their samples out of order: order by sim_time_ns.
  void setStateSink(std::function<void(const RobotState&)> sink);

  /// Plans from the robot's position to `goal` on a snapshot of the global costmap and emits a
  /// plan event; `record_goal` makes it the robot's current goal (BackUp's plan to the dock does
  /// not). Blocking: call from a worker thread.
  PlanResult plan(const Pose& goal, bool record_goal = true);
  /// Whether `goal` differs from the goal last planned for (no goal yet: false).
  bool goalDiffers(const Pose& goal) const;

  /// Starts following `path` (replacing any motion); returns the motion's id.
  std::uint64_t follow(std::vector<Eigen::Vector2d> path, bool to_dock = false);
  /// Starts turning in place by `angle` radians.
  std::uint64_t spin(double angle);
  /// Stops motion `id` if it is still the current one (the robot decelerates).
  void halt(std::uint64_t id);
  MotionResult motion(std::uint64_t id) const;

  /// Forgets the observed obstacles of the given costmaps. Returns false on no such map.
  static std::optional<CostmapKind> costmapKind(std::string_view name);
  void clearCostmap(CostmapKind which);

  /// Another robot's latest state (from telemetry), used from the next step on; ignored for
  /// this robot's own name. Never blocks on a step in progress. A state `NavState::Off` is a
  /// powered-off robot's body: an obstacle this robot sees only with its range sensor, until a
  /// newer state of that robot says it is on again.
  void updateOther(const RobotState& other);

  /// Power. Switched off, the robot stops at once where it is (its motion fails, "power off"),
  /// its battery holds its charge, and it sends no state; state() says NavState::Off, which is
  /// what the other robots are given for its body. Switched on, it carries on from that pose
  /// with that battery (docs/simulator.md, "Power").
  void setPowered(bool on);
  bool powered() const;
  /// Puts the robot at `pose` with `battery` (a robot switched on again in a new agent, where
  /// its last life left it); before the first step.
  void restore(const Pose& pose, double battery);

  double battery() const;
  bool docked() const;
  Pose pose() const;

  /// Copies of the costmaps as they are now (tests, tools).
  Costmap globalCostmap() const;
  Costmap localCostmap() const;

  FollowLimits follow_limits;

 private:
  struct Motion {
    enum class Kind { None, Follow, Spin };
    Kind kind = Kind::None;
    std::uint64_t id = 0;
    std::optional<PathFollower> follower;
    bool to_dock = false;
    double spin_left = 0.0;  ///< Remaining angle (signed).
    double blocked_for = 0.0;
    double off_path_for = 0.0;
    double robot_blocked_for = 0.0;
    double waited_for_way = 0.0;  ///< Waiting for a robot without priority to give way.
    bool blocked = false;
    MotionResult result;
  };

  SimDuration nowLocked() const { return start_ + SimDuration(steps_ * step_ns_); }
  void stepLocked();
  void applyEventsLocked(SimDuration until);
  void observeLocked();
  void mergeInboxLocked();
  /// A powered-off robot's body as an obstacle of this robot's world, or gone from it.
  void setBodyLocked(const RobotState& body);
  void removeBodyLocked(const std::string& robot);
  void rebuildCostmapsLocked();
  bool dockedLocked() const;
  Eigen::Vector2d motionCommandLocked(double dt);
  Eigen::Vector2d followCommandLocked(double dt);
  /// Whether `other` is driving and facing this robot: the two are meeting head on.
  bool meetsHeadOnLocked(const RobotState& other) const;
  /// The other robot in front on `ahead`, if any.
  const RobotState* robotAheadLocked(const std::vector<Eigen::Vector2d>& ahead) const;
  /// Replaces the path with one round the robots in the way; false when there is none.
  bool detourLocked(const RobotState& blocker);
  bool pathAheadBlockedLocked(const std::vector<Eigen::Vector2d>& ahead) const;
  /// True when moving from the current pose to `next` makes an overlap (with the map, an
  /// obstacle or a robot) appear or grow.
  bool worsensOverlapLocked(const Eigen::Vector2d& next) const;
  double mapClearance(const Eigen::Vector2d& p) const;
  bool stale(const RobotState& other) const;
  std::uint64_t startMotionLocked(Motion motion);
  void finishMotionLocked(MotionResult::Status status, std::string reason);
  void eventLocked(std::string text);
  RobotState stateLocked() const;
  /// Publishes what the steps queued, in order, outside the state lock.
  void flush(std::unique_lock<std::mutex>& lock);

  WorldConfig world_;
  RobotConfig config_;
  DiffDrive drive_;
  mutable std::mutex mutex_;
  std::mutex sink_mutex_;  ///< Serialises calls of the sink; never held with mutex_.
  SimDuration start_{0};
  std::int64_t step_ns_ = 10'000'000;
  std::int64_t steps_ = 0;
  DriveState state_;
  Battery battery_;
  double distance_ = 0.0;
  std::uint32_t goals_reached_ = 0;
  std::uint32_t event_seq_ = 0;
  std::uint32_t plans_ = 0;
  std::string last_event_;
  std::vector<RecentEvent> recent_events_;  ///< The last kRecentEvents, oldest first.
  std::optional<Pose> goal_;
  bool planning_ = false;
  bool powered_ = true;
  Motion motion_;
  std::uint64_t next_motion_id_ = 1;
  std::vector<std::pair<std::uint64_t, MotionResult>> finished_;  ///< Recent, newest last.
  std::size_t next_event_ = 0;
  std::vector<Obstacle> present_;      ///< Scenario obstacles in the world now.
  std::vector<Obstacle> seen_global_;  ///< Observed and not yet cleared.
  std::vector<Obstacle> seen_local_;
  std::vector<RobotState> others_;
  /// The powered-off robots' bodies: their last state (an obstacle each, in present_).
  std::vector<RobotState> bodies_;
  /// updateOther's samples, merged into others_ at the next step: the DDS thread that delivers
  /// them never waits for a step.
  std::mutex inbox_mutex_;
  std::vector<RobotState> inbox_;
  Costmap static_costmap_;  ///< The map inflated by radius + clearance; never changes.
  Costmap global_;
  Costmap local_;
  bool costmaps_dirty_ = true;
  std::int64_t telemetry_steps_ = 10;
  std::vector<RobotState> outbox_;
  std::function<void(const RobotState&)> sink_;
};

}  // namespace canopy::sim
