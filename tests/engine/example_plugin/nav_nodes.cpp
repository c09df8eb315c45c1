// A worked example of user nodes, built as a plugin (a shared object loaded with
// NodeRegistry::loadPlugin). Three nodes show the three kinds of user node:
//   BatteryOk   a condition            reads a float port
//   MoveTo      a stateful action      advances a simulated robot on every tick
//   PlanPath    an asynchronous action computes on its own thread and wakes the tree when done

#include <atomic>
#include <cmath>
#include <thread>

#include "canopy/engine/registry.h"

namespace canopy::examples {

using namespace canopy::format;
using namespace canopy::engine;

class BatteryOk final : public ConditionNode {
 public:
  static constexpr std::string_view kLevel = "level";
  static constexpr std::string_view kMinimum = "minimum";
  static constexpr std::string_view kDescription = "True while the battery is above a minimum.";
  static PortList providedPorts() {
    return {inputPort<double>(kLevel, "charge, 0 to 1"),
            inputPort<double>(kMinimum, "lowest acceptable charge", 0.2)};
  }
  explicit BatteryOk(const NodeContext& ctx)
      : level_(ctx.input<double>(kLevel)), minimum_(ctx.input<double>(kMinimum)) {}
  bool check() override { return level_.get() > minimum_.get(); }

 private:
  InputPort<double> level_;
  InputPort<double> minimum_;
};

class MoveTo final : public StatefulActionNode {
 public:
  static constexpr std::string_view kGoal = "goal";
  static constexpr std::string_view kSpeed = "speed";
  static constexpr std::string_view kPose = "pose";
  static constexpr std::string_view kDescription =
      "Drives the simulated robot in a straight line to the goal.";
  static PortList providedPorts() {
    return {inputPort<Pose2D>(kGoal, "target pose"),
            inputPort<double>(kSpeed, "metres per second", 1.0),
            inoutPort<Pose2D>(kPose, "the robot's pose, updated while moving")};
  }
  explicit MoveTo(const NodeContext& ctx)
      : goal_(ctx.input<Pose2D>(kGoal)),
        speed_(ctx.input<double>(kSpeed)),
        pose_(ctx.output<Pose2D>(kPose)),
        clock_(ctx.clock()) {}

  NodeStatus onStart() override {
    last_ = clock_.now();
    return arrived() ? NodeStatus::Success : NodeStatus::Running;
  }
  NodeStatus onRunning() override {
    const Duration now = clock_.now();
    const double step = speed_.get() * std::chrono::duration<double>(now - last_).count();
    last_ = now;
    Pose2D p = pose_.get();
    const Pose2D g = goal_.get();
    const double dx = g.x - p.x, dy = g.y - p.y;
    const double distance = std::hypot(dx, dy);
    if (distance <= step) {
      pose_.set(g);
      return NodeStatus::Success;
    }
    p.x += dx / distance * step;
    p.y += dy / distance * step;
    p.yaw = std::atan2(dy, dx);
    pose_.set(p);
    return NodeStatus::Running;
  }
  void onHalted() override {}

 private:
  bool arrived() const {
    const Pose2D p = pose_.get(), g = goal_.get();
    return std::hypot(g.x - p.x, g.y - p.y) < 1e-9;
  }
  InputPort<Pose2D> goal_;
  InputPort<double> speed_;
  OutputPort<Pose2D> pose_;
  const Clock& clock_;
  Duration last_{0};
};

class PlanPath final : public StatefulActionNode {
 public:
  static constexpr std::string_view kGoal = "goal";
  static constexpr std::string_view kWaypoints = "waypoints";
  static constexpr std::string_view kDescription =
      "Plans evenly spaced waypoints to the goal on a worker thread.";
  static PortList providedPorts() {
    return {inputPort<Pose2D>(kGoal, "target pose"),
            outputPort<std::vector<Pose2D>>(kWaypoints, "the planned waypoints")};
  }
  explicit PlanPath(const NodeContext& ctx)
      : goal_(ctx.input<Pose2D>(kGoal)),
        waypoints_(ctx.output<std::vector<Pose2D>>(kWaypoints)),
        waker_(ctx.waker()) {}
  ~PlanPath() override { stop(); }

  NodeStatus onStart() override {
    stop();
    done_ = false;
    cancel_ = false;
    worker_ = std::thread([this, goal = goal_.get()] {
      std::vector<Pose2D> plan;
      for (int i = 1; i <= 10 && !cancel_; ++i)
        plan.push_back({goal.x * i / 10, goal.y * i / 10, 0});
      result_ = std::move(plan);
      done_ = true;
      waker_.wake();  // the tree reacts now, not at its next period
    });
    return NodeStatus::Running;
  }
  NodeStatus onRunning() override {
    if (!done_) return NodeStatus::Running;
    stop();
    waypoints_.set(std::move(result_));
    return NodeStatus::Success;
  }
  void onHalted() override {
    cancel_ = true;
    stop();
  }

 private:
  void stop() {
    if (worker_.joinable()) worker_.join();
  }
  InputPort<Pose2D> goal_;
  OutputPort<std::vector<Pose2D>> waypoints_;
  Waker waker_;
  std::thread worker_;
  std::atomic<bool> done_{false};
  std::atomic<bool> cancel_{false};
  std::vector<Pose2D> result_;
};

}  // namespace canopy::examples

CANOPY_REGISTER_NODE(canopy::examples::BatteryOk, "BatteryOk", Any);
CANOPY_REGISTER_NODE(canopy::examples::MoveTo, "MoveTo", Robot);
CANOPY_REGISTER_NODE(canopy::examples::PlanPath, "PlanPath", Planner);
