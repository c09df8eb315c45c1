// A tote lifter's own nodes, built outside canopy's tree against the installed package
// (CMakeLists.txt beside this file): the lift of the robot an agent drives, raised and lowered at
// a set rate on the agent's clock, so a simulated run at --speed 5 lifts five times as fast.

#include <canopy/engine/host_context.h>
#include <canopy/engine/registry.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace lifter {

using namespace canopy::format;
using namespace canopy::engine;

/// The lift of this process's robot: an agent runs exactly one host, so there is one per process.
/// A real robot's plugin would command its lift controller here.
class Lift {
 public:
  static constexpr double kMaxHeight = 1.0;  ///< metres

  static Lift& ofThisRobot() {
    static Lift lift;
    return lift;
  }
  double height() const { return height_; }
  void setHeight(double height) { height_ = std::clamp(height, 0.0, kMaxHeight); }

 private:
  double height_ = 0;
};

/// Moves the lift from where it was at the start to `target` at `rate` (m/s), `elapsed` after the
/// start; RUNNING until it is there.
class LiftMotion {
 public:
  explicit LiftMotion(const Clock& clock) : clock_(clock) {}

  void start() {
    started_ = clock_.now();
    from_ = Lift::ofThisRobot().height();
  }
  NodeStatus step(double target, double rate) {
    const double seconds = std::chrono::duration<double>(clock_.now() - started_).count();
    const double travelled = rate * seconds;
    const double distance = std::abs(target - from_);
    const bool arrived = travelled >= distance;
    const double height = arrived ? target : from_ + std::copysign(travelled, target - from_);
    Lift::ofThisRobot().setHeight(height);
    return arrived ? NodeStatus::Success : NodeStatus::Running;
  }

 private:
  const Clock& clock_;
  Duration started_{0};
  double from_ = 0;
};

/// Raises (or lowers) the lift to `height`; fails at once for a height the lift cannot reach.
class RaiseLift final : public StatefulActionNode {
 public:
  static constexpr std::string_view kHeight = "height";
  static constexpr std::string_view kRate = "rate";
  static constexpr std::string_view kReached = "reached";
  static constexpr std::string_view kDescription = "Moves the lift to `height` metres.";
  static PortList providedPorts() {
    return {inputPort<double>(kHeight, "target height, 0 to 1 m"),
            inputPort<double>(kRate, "lift speed, m/s", 0.2),
            outputPort<double>(kReached, "the lift's height when it stopped")};
  }
  explicit RaiseLift(const NodeContext& ctx)
      : height_(ctx.input<double>(kHeight)),
        rate_(ctx.input<double>(kRate)),
        reached_(ctx.output<double>(kReached)),
        motion_(ctx.clock()) {}

  NodeStatus onStart() override {
    if (height_.get() < 0 || height_.get() > Lift::kMaxHeight || rate_.get() <= 0) {
      return NodeStatus::Failure;
    }
    motion_.start();
    return onRunning();
  }
  NodeStatus onRunning() override {
    const NodeStatus status = motion_.step(height_.get(), rate_.get());
    reached_.set(Lift::ofThisRobot().height());
    if (status == NodeStatus::Success) {
      std::fprintf(stderr, "lift: %s raised its lift to %.2f m\n", hostContext().host.c_str(),
                   Lift::ofThisRobot().height());
    }
    return status;
  }
  void onHalted() override { reached_.set(Lift::ofThisRobot().height()); }

 private:
  InputPort<double> height_;
  InputPort<double> rate_;
  OutputPort<double> reached_;
  LiftMotion motion_;
};

/// Lowers the lift all the way, e.g. before driving on.
class LowerLift final : public StatefulActionNode {
 public:
  static constexpr std::string_view kRate = "rate";
  static constexpr std::string_view kDescription = "Lowers the lift to the floor.";
  static PortList providedPorts() { return {inputPort<double>(kRate, "lift speed, m/s", 0.2)}; }
  explicit LowerLift(const NodeContext& ctx)
      : rate_(ctx.input<double>(kRate)), motion_(ctx.clock()) {}

  NodeStatus onStart() override {
    if (rate_.get() <= 0) return NodeStatus::Failure;
    motion_.start();
    return onRunning();
  }
  NodeStatus onRunning() override { return motion_.step(0.0, rate_.get()); }
  void onHalted() override {}

 private:
  InputPort<double> rate_;
  LiftMotion motion_;
};

/// True when the lift is within `tolerance` of `height`.
class LiftAt final : public ConditionNode {
 public:
  static constexpr std::string_view kHeight = "height";
  static constexpr std::string_view kTolerance = "tolerance";
  static constexpr std::string_view kDescription = "True when the lift is at `height` metres.";
  static PortList providedPorts() {
    return {inputPort<double>(kHeight, "height, m"),
            inputPort<double>(kTolerance, "allowed difference, m", 0.01)};
  }
  explicit LiftAt(const NodeContext& ctx)
      : height_(ctx.input<double>(kHeight)), tolerance_(ctx.input<double>(kTolerance)) {}
  bool check() override {
    return std::abs(Lift::ofThisRobot().height() - height_.get()) <= tolerance_.get();
  }

 private:
  InputPort<double> height_;
  InputPort<double> tolerance_;
};

CANOPY_REGISTER_NODE(RaiseLift, "RaiseLift", Robot);
CANOPY_REGISTER_NODE(LowerLift, "LowerLift", Robot);
CANOPY_REGISTER_NODE(LiftAt, "LiftAt", Robot);

}  // namespace lifter
