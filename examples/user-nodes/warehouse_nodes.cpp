// User nodes for a warehouse robot, built as a plugin. Each node follows the
// one node contract (engine/include/canopy/engine/user_node.h): port names
// as constants, a static list of ports with descriptions, a constructor that
// resolves its ports once, and one registration macro.
//
//   canopy nodes build/examples/user-nodes/libwarehouse_nodes.so -o nodes.json
//   canopy check --nodes nodes.json examples/user-nodes/programs/warehouse.task

#include "canopy/engine/registry.h"

namespace canopy::examples {

using namespace canopy::format;
using namespace canopy::engine;

/// A condition: finishes within the tick that asks it.
class ShelfHasItems final : public ConditionNode {
 public:
  static constexpr std::string_view kShelf = "shelf";
  static constexpr std::string_view kDescription = "True when the shelf still holds items.";
  static PortList providedPorts() {
    return {inputPort<std::int64_t>(kShelf, "shelf number, 0 to 9")};
  }
  explicit ShelfHasItems(const NodeContext& ctx) : shelf_(ctx.input<std::int64_t>(kShelf)) {}
  // The simulated warehouse has stock on the even shelves.
  bool check() override { return shelf_.get() >= 0 && shelf_.get() < 10 && shelf_.get() % 2 == 0; }

 private:
  InputPort<std::int64_t> shelf_;
};

/// A stateful action: RUNNING while the arm picks, one item per `per_item`.
class PickItems final : public StatefulActionNode {
 public:
  static constexpr std::string_view kCount = "count";
  static constexpr std::string_view kPerItem = "per_item";
  static constexpr std::string_view kPicked = "picked";
  static constexpr std::string_view kDescription = "Picks `count` items from the shelf in front.";
  static PortList providedPorts() {
    return {inputPort<std::int64_t>(kCount, "how many items", std::int64_t{1}),
            inputPort<Duration>(kPerItem, "time to pick one item",
                                Duration(std::chrono::milliseconds(500))),
            outputPort<std::int64_t>(kPicked, "items picked so far")};
  }
  explicit PickItems(const NodeContext& ctx)
      : count_(ctx.input<std::int64_t>(kCount)),
        per_item_(ctx.input<Duration>(kPerItem)),
        picked_(ctx.output<std::int64_t>(kPicked)),
        clock_(ctx.clock()) {}

  NodeStatus onStart() override {
    started_ = clock_.now();
    picked_.set(0);
    return count_.get() <= 0 ? NodeStatus::Success : NodeStatus::Running;
  }
  NodeStatus onRunning() override {
    std::int64_t done = (clock_.now() - started_) / per_item_.get();
    picked_.set(std::min(done, count_.get()));
    return done >= count_.get() ? NodeStatus::Success : NodeStatus::Running;
  }
  void onHalted() override {}

 private:
  InputPort<std::int64_t> count_;
  InputPort<Duration> per_item_;
  OutputPort<std::int64_t> picked_;
  const Clock& clock_;
  Duration started_{0};
};

CANOPY_REGISTER_NODE(ShelfHasItems, "ShelfHasItems", Robot);
CANOPY_REGISTER_NODE(PickItems, "PickItems", Robot);

}  // namespace canopy::examples
