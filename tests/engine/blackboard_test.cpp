#include "canopy/engine/blackboard.h"

#include <gtest/gtest.h>

#include "canopy/engine/user_node.h"
#include "test_support.h"

namespace {
struct Path {
  std::vector<canopy::format::Pose2D> points;
};
}  // namespace
CANOPY_OPAQUE_TYPE(Path, "Path");

namespace canopy::engine {

using namespace canopy::format;
namespace {

using S = NodeStatus;

/// Reads a pose and a speed (with a default), writes a distance, an opaque path and a count.
class PlanPath final : public SyncActionNode {
 public:
  static constexpr std::string_view kGoal = "goal";
  static constexpr std::string_view kSpeed = "speed";
  static constexpr std::string_view kPath = "path";
  static constexpr std::string_view kCount = "count";
  static PortList providedPorts() {
    return {inputPort<Pose2D>(kGoal, "where to go"),
            inputPort<double>(kSpeed, "metres per second", 0.5),
            outputPort<Path>(kPath, "the plan"), inoutPort<std::int64_t>(kCount, "plans made")};
  }
  explicit PlanPath(const NodeContext& ctx)
      : goal_(ctx.input<Pose2D>(kGoal)),
        speed_(ctx.input<double>(kSpeed)),
        path_(ctx.output<Path>(kPath)),
        count_(ctx.output<std::int64_t>(kCount)) {}
  NodeStatus tick() override {
    path_.set(Path{{Pose2D{}, goal_.get()}});
    count_.set(count_.get() + 1);
    return speed_.get() > 0 ? NodeStatus::Success : NodeStatus::Failure;
  }

 private:
  InputPort<Pose2D> goal_;
  InputPort<double> speed_;
  OutputPort<Path> path_;
  OutputPort<std::int64_t> count_;
};

/// Reads the opaque path.
class PathLength final : public ConditionNode {
 public:
  static PortList providedPorts() { return {inputPort<Path>("path", "the plan")}; }
  explicit PathLength(const NodeContext& ctx) : path_(ctx.input<Path>("path")) {}
  bool check() override {
    const Path* p = path_.get();
    return p != nullptr && p->points.size() == 2;
  }

 private:
  InputPort<Path> path_;
};

struct PortFixture : EngineFixture {
  PortFixture() {
    registry.add<PlanPath>("PlanPath", Placement::Planner);
    registry.add<PathLength>("PathLength", Placement::Any);
  }
};

TEST(Blackboard, TypedPortsReadAndWriteSlotsAndConstants) {
  PortFixture f;
  TreeBuilder b;
  b.slot("goal", Pose2D{3, 4, 0}).slot("count", std::int64_t{10}).opaqueSlot("plan", "Path");
  b.sequence("root").user("checkEmpty", "PathLength", {{"path", "$plan"}}).end();
  auto empty = f.make(b);
  EXPECT_EQ(empty->tickOnce(), S::Failure);  // nothing written yet: get() is nullptr

  TreeBuilder b2;
  b2.slot("goal", Pose2D{3, 4, 0}).slot("count", std::int64_t{10}).opaqueSlot("plan", "Path");
  b2.sequence("root")
      .user("plan", "PlanPath", {{"goal", "$goal"}, {"path", "$plan"}, {"count", "$count"}})
      .user("planSlow", "PlanPath", {{"goal", "(1, 1, 0)"}, {"speed", "0"}, {"count", "$count"}})
      .end();
  auto tree = f.make(b2);
  EXPECT_EQ(tree->tickOnce(), S::Failure);  // the second has speed 0 (an int literal for a float)
  EXPECT_EQ(tree->blackboard().get<std::int64_t>("count"), 12);
  const auto* any = tree->blackboard().address<Path>(tree->blackboard().find("plan"));
  ASSERT_TRUE(any->has_value());
  EXPECT_EQ(std::any_cast<Path>(*any).points[1], (Pose2D{3, 4, 0}));
}

TEST(Blackboard, PortMistakesFailAtLoadNamingTheNode) {
  PortFixture f;
  auto load_error = [&](TreeBuilder& b) -> std::string {
    try {
      f.make(b);
    } catch (const LoadError& e) {
      return e.what();
    }
    return "";
  };
  TreeBuilder wrong_type;
  wrong_type.slot("goal", 1.0).sequence("root").user("p", "PlanPath", {{"goal", "$goal"}}).end();
  EXPECT_NE(load_error(wrong_type)
                .find("root/p: port 'goal' (pose) is bound to slot 'goal' of "
                      "type float"),
            std::string::npos);
  TreeBuilder missing;
  missing.sequence("root").user("p", "PlanPath").end();
  EXPECT_NE(load_error(missing).find("root/p: port 'goal' is not bound"), std::string::npos);
  TreeBuilder unknown;
  unknown.sequence("root").user("p", "PlanPath", {{"goal", "(0,0,0)"}, {"speeed", "1.0"}}).end();
  EXPECT_NE(load_error(unknown).find("'speeed' is not a port of PlanPath"), std::string::npos);
}

TEST(Blackboard, ParametersAreBoundAtInstantiation) {
  EngineFixture f;
  TreeBuilder b;
  b.parameter("robot", std::string("r0")).slot("fixed", 1.0);
  b.condition("is_r1", "load robot; push.s \"r1\"; eq.s");
  const TreeSpec spec = b.build();
  TreeOptions options;
  options.registry = &f.registry;
  options.clock = &f.clock;
  options.parameters = {{"robot", Value("r1")}};
  Tree tree(spec, options);
  EXPECT_EQ(tree.tickOnce(), S::Success);
  options.parameters = {{"fixed", Value(2.0)}};
  EXPECT_THROW(Tree(spec, options), LoadError);
  options.parameters = {{"robot", Value(3.0)}};
  EXPECT_THROW(Tree(spec, options), LoadError);
}

TEST(Blackboard, GenericValuesAndTypeChecks) {
  BlackboardSpec spec;
  spec.slots.push_back(
      {"a", {BaseType::Int, true}, "", Value(std::vector<std::int64_t>{1, 2}), false});
  spec.slots.push_back({"s", {BaseType::String, false}, "", Value("x"), false});
  Blackboard bb(spec);
  EXPECT_EQ(bb.value(0), Value(std::vector<std::int64_t>{1, 2}));
  bb.assign(1, Value("long enough to leave the small string buffer"));
  EXPECT_EQ(bb.get<std::string>("s"), "long enough to leave the small string buffer");
  EXPECT_THROW(bb.assign(1, Value(1.0)), SpecError);
  EXPECT_THROW(bb.address<double>(0), SpecError);
  EXPECT_THROW(bb.get<double>("missing"), SpecError);
}

}  // namespace
}  // namespace canopy::engine
