// The std.nav nodes (stdlib/std/nav.task) against the simulated robot: each node holds the
// process's NavHost and catches the simulation up to its tree's clock on every tick.

#include <atomic>
#include <cmath>
#include <memory>
#include <thread>

#include "canopy/engine/registry.h"
#include "nav_host.h"
#include "nav_path.h"

namespace canopy::nav {

using namespace canopy::format;
using namespace canopy::engine;

namespace {

sim::Pose toPose(const Pose2D& p) {
  return {p.x, p.y, p.yaw};
}

/// A plan computed on a worker thread; the job outlives a halted node until it finishes.
struct PlanJob {
  std::atomic<bool> done{false};
  sim::PlanResult result;
};

class PlanWorker {
 public:
  ~PlanWorker() { join(); }
  void start(std::shared_ptr<NavHost> host, sim::Pose goal, bool record_goal, Waker waker) {
    join();
    job_ = std::make_shared<PlanJob>();
    if (host->synchronous()) {
      // On virtual time a plan takes no time: computed now, taken at the next tick.
      job_->result = host->simulator().plan(goal, record_goal);
      job_->done = true;
      waker.wake();
      return;
    }
    thread_ = std::thread([host = std::move(host), job = job_, goal, record_goal, waker] {
      job->result = host->simulator().plan(goal, record_goal);
      job->done = true;
      waker.wake();
    });
  }
  bool done() const { return job_ && job_->done; }
  sim::PlanResult take() {
    join();
    return std::move(job_->result);
  }
  void join() {
    if (thread_.joinable()) thread_.join();
  }

 private:
  std::shared_ptr<PlanJob> job_;
  std::thread thread_;
};

/// A node that drives a motion of the simulator (follow, spin) and reports its outcome.
class MotionNode : public StatefulActionNode {
 protected:
  explicit MotionNode(const NodeContext& ctx) : host_(NavHost::acquire(ctx)) {}
  NodeStatus poll() {
    host_->catchUp();
    switch (host_->simulator().motion(motion_).status) {
      case sim::MotionResult::Status::Running:
        return NodeStatus::Running;
      case sim::MotionResult::Status::Succeeded:
        return NodeStatus::Success;
      default:
        return NodeStatus::Failure;
    }
  }
  void haltMotion() { host_->simulator().halt(motion_); }

  std::shared_ptr<NavHost> host_;
  std::uint64_t motion_ = 0;
};

}  // namespace

class ComputePathToPose final : public StatefulActionNode {
 public:
  static constexpr std::string_view kGoal = "goal";
  static constexpr std::string_view kPath = "path";
  static constexpr std::string_view kDescription =
      "Plans a collision-free path from the robot's pose to the goal on the global costmap.";
  static PortList providedPorts() {
    return {inputPort<Pose2D>(kGoal, "where to go"),
            outputPort<sim::NavPath>(kPath, "the planned path")};
  }
  explicit ComputePathToPose(const NodeContext& ctx)
      : goal_(ctx.input<Pose2D>(kGoal)),
        path_(ctx.output<sim::NavPath>(kPath)),
        waker_(ctx.waker()),
        host_(NavHost::acquire(ctx)) {}

  NodeStatus onStart() override {
    host_->catchUp();
    goal_at_start_ = goal_.get();
    worker_.start(host_, toPose(goal_at_start_), true, waker_);
    return NodeStatus::Running;
  }
  NodeStatus onRunning() override {
    host_->catchUp();
    if (!worker_.done()) return NodeStatus::Running;
    sim::PlanResult result = worker_.take();
    if (!result.ok) return NodeStatus::Failure;
    path_.set(sim::NavPath{std::move(result.points), goal_at_start_});
    return NodeStatus::Success;
  }
  // The plan is bounded by the world's planning time; a halted node's plan is dropped when the
  // node next starts or is destroyed.
  void onHalted() override {}

 private:
  InputPort<Pose2D> goal_;
  OutputPort<sim::NavPath> path_;
  Waker waker_;
  std::shared_ptr<NavHost> host_;
  PlanWorker worker_;
  Pose2D goal_at_start_;
};

class FollowPath final : public MotionNode {
 public:
  static constexpr std::string_view kPath = "path";
  static constexpr std::string_view kDescription =
      "Follows the path within the robot's limits; fails when blocked or off the path too long.";
  static PortList providedPorts() { return {inputPort<sim::NavPath>(kPath, "the path to follow")}; }
  explicit FollowPath(const NodeContext& ctx)
      : MotionNode(ctx), path_(ctx.input<sim::NavPath>(kPath)) {}

  NodeStatus onStart() override {
    host_->catchUp();
    const sim::NavPath* path = path_.get();
    if (path == nullptr || path->points.empty()) return NodeStatus::Failure;
    motion_ = host_->simulator().follow(path->points);
    return poll();
  }
  NodeStatus onRunning() override { return poll(); }
  void onHalted() override { haltMotion(); }

 private:
  InputPort<sim::NavPath> path_;
};

class Spin final : public MotionNode {
 public:
  static constexpr std::string_view kAngle = "angle";
  static constexpr std::string_view kDescription = "Turns in place by `angle` radians.";
  static PortList providedPorts() {
    return {inputPort<double>(kAngle, "radians, positive counter-clockwise", 1.57)};
  }
  explicit Spin(const NodeContext& ctx) : MotionNode(ctx), angle_(ctx.input<double>(kAngle)) {}

  NodeStatus onStart() override {
    host_->catchUp();
    motion_ = host_->simulator().spin(angle_.get());
    return poll();
  }
  NodeStatus onRunning() override { return poll(); }
  void onHalted() override { haltMotion(); }

 private:
  InputPort<double> angle_;
};

class BackUp final : public MotionNode {
 public:
  static constexpr std::string_view kDescription = "Drives back to the robot's dock.";
  static PortList providedPorts() { return {}; }
  explicit BackUp(const NodeContext& ctx) : MotionNode(ctx), waker_(ctx.waker()) {}

  NodeStatus onStart() override {
    host_->catchUp();
    if (host_->simulator().docked()) return NodeStatus::Success;
    planning_ = true;
    worker_.start(host_, host_->simulator().config().dock, false, waker_);
    return NodeStatus::Running;
  }
  NodeStatus onRunning() override {
    if (!planning_) return poll();
    host_->catchUp();
    if (!worker_.done()) return NodeStatus::Running;
    planning_ = false;
    const sim::PlanResult plan = worker_.take();
    if (!plan.ok) return NodeStatus::Failure;
    motion_ = host_->simulator().follow(plan.points, true);
    return poll();
  }
  void onHalted() override {
    if (!planning_) haltMotion();
    planning_ = false;
  }

 private:
  Waker waker_;
  PlanWorker worker_;
  bool planning_ = false;
};

class ClearCostmap final : public SyncActionNode {
 public:
  static constexpr std::string_view kMap = "map";
  static constexpr std::string_view kDescription =
      "Forgets the obstacles the global, local or all costmaps have seen so far.";
  static PortList providedPorts() {
    return {inputPort<std::string>(kMap, "global, local or all", std::string("all"))};
  }
  explicit ClearCostmap(const NodeContext& ctx)
      : map_(ctx.input<std::string>(kMap)), host_(NavHost::acquire(ctx)) {}
  NodeStatus tick() override {
    host_->catchUp();
    const auto kind = sim::Simulator::costmapKind(map_.get());
    if (!kind) return NodeStatus::Failure;
    host_->simulator().clearCostmap(*kind);
    return NodeStatus::Success;
  }

 private:
  InputPort<std::string> map_;
  std::shared_ptr<NavHost> host_;
};

class IsBatteryLow final : public ConditionNode {
 public:
  static constexpr std::string_view kThreshold = "threshold";
  static constexpr std::string_view kDescription = "True while the battery is below a threshold.";
  static PortList providedPorts() { return {inputPort<double>(kThreshold, "charge, 0 to 1", 0.2)}; }
  explicit IsBatteryLow(const NodeContext& ctx)
      : threshold_(ctx.input<double>(kThreshold)), host_(NavHost::acquire(ctx)) {}
  bool check() override {
    host_->catchUp();
    return host_->simulator().battery() < threshold_.get();
  }

 private:
  InputPort<double> threshold_;
  std::shared_ptr<NavHost> host_;
};

class GoalUpdated final : public ConditionNode {
 public:
  static constexpr std::string_view kGoal = "goal";
  static constexpr std::string_view kDescription =
      "True when the goal changed since this node last ran: a new goal preempted the current one.";
  static PortList providedPorts() { return {inputPort<Pose2D>(kGoal, "the current goal")}; }
  explicit GoalUpdated(const NodeContext& ctx)
      : goal_(ctx.input<Pose2D>(kGoal)), host_(NavHost::acquire(ctx)) {}
  bool check() override {
    host_->catchUp();
    const Pose2D goal = goal_.get();
    // The first time, compare with the goal the robot last planned for.
    const bool changed = seen_ ? !(last_ == goal) : host_->simulator().goalDiffers(toPose(goal));
    seen_ = true;
    last_ = goal;
    return changed;
  }

 private:
  InputPort<Pose2D> goal_;
  std::shared_ptr<NavHost> host_;
  bool seen_ = false;
  Pose2D last_;
};

class GoalReached final : public ConditionNode {
 public:
  static constexpr std::string_view kGoal = "goal";
  static constexpr std::string_view kTolerance = "tolerance";
  static constexpr std::string_view kDescription =
      "True when the robot is within `tolerance` metres of the goal.";
  static PortList providedPorts() {
    return {inputPort<Pose2D>(kGoal, "the goal"), inputPort<double>(kTolerance, "metres", 0.25)};
  }
  explicit GoalReached(const NodeContext& ctx)
      : goal_(ctx.input<Pose2D>(kGoal)),
        tolerance_(ctx.input<double>(kTolerance)),
        host_(NavHost::acquire(ctx)) {}
  bool check() override {
    host_->catchUp();
    const sim::Pose p = host_->simulator().pose();
    const Pose2D g = goal_.get();
    return std::hypot(p.x - g.x, p.y - g.y) <= tolerance_.get();
  }

 private:
  InputPort<Pose2D> goal_;
  InputPort<double> tolerance_;
  std::shared_ptr<NavHost> host_;
};

}  // namespace canopy::nav

CANOPY_REGISTER_NODE(canopy::nav::ComputePathToPose, "ComputePathToPose", Robot);
CANOPY_REGISTER_NODE(canopy::nav::FollowPath, "FollowPath", Robot);
CANOPY_REGISTER_NODE(canopy::nav::Spin, "Spin", Robot);
CANOPY_REGISTER_NODE(canopy::nav::BackUp, "BackUp", Robot);
CANOPY_REGISTER_NODE(canopy::nav::ClearCostmap, "ClearCostmap", Robot);
CANOPY_REGISTER_NODE(canopy::nav::IsBatteryLow, "IsBatteryLow", Robot);
CANOPY_REGISTER_NODE(canopy::nav::GoalUpdated, "GoalUpdated", Robot);
CANOPY_REGISTER_NODE(canopy::nav::GoalReached, "GoalReached", Robot);
