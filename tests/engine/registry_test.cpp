#include "canopy/engine/registry.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "canopy/engine/tick_loop.h"
#include "canopy/format/tree_format.h"
#include "test_support.h"

namespace canopy::engine {

using namespace canopy::format;
namespace {

using namespace std::chrono_literals;
using S = NodeStatus;

class Beep final : public SyncActionNode {
 public:
  static constexpr std::string_view kTimes = "times";
  static PortList providedPorts() {
    return {inputPort<std::int64_t>(kTimes, "how often", std::int64_t{2})};
  }
  explicit Beep(const NodeContext& ctx) : times_(ctx.input<std::int64_t>(kTimes)) {}
  NodeStatus tick() override {
    return times_.get() > 0 ? NodeStatus::Success : NodeStatus::Failure;
  }

 private:
  InputPort<std::int64_t> times_;
};

}  // namespace
}  // namespace canopy::engine

CANOPY_REGISTER_NODE(canopy::engine::Beep, "Beep", Robot);

namespace canopy::engine {
namespace {

TEST(Registry, TheMacroRegistersProgramNodesInTheGlobalRegistry) {
  const NodeTypeInfo* beep = NodeRegistry::global().find("Beep");
  ASSERT_NE(beep, nullptr);
  EXPECT_EQ(beep->role, NodeRole::Action);
  EXPECT_FALSE(beep->stateful);
  EXPECT_EQ(beep->placement, Placement::Robot);
  EXPECT_EQ(beep->source, "program");
  TreeBuilder b;
  b.user("root", "Beep");
  Tree tree(b.build());  // the global registry is the default
  EXPECT_EQ(tree.tickOnce(), S::Success);
}

TEST(Registry, DuplicateNamesAreRejected) {
  NodeRegistry registry;
  registry.add<Beep>("Beep", Placement::Any);
  EXPECT_THROW(registry.add<Beep>("Beep", Placement::Any), std::invalid_argument);
}

TEST(Registry, TheManifestDescribesPortsKindsAndPlacement) {
  NodeRegistry registry;
  testing::registerScriptedNodes(registry);
  registry.add<Beep>("Beep", Placement::Robot);
  const auto manifest = nlohmann::json::parse(registry.manifestJson());
  EXPECT_EQ(manifest["canopy_manifest"], 1);
  ASSERT_EQ(manifest["nodes"].size(), 4u);
  const auto& beep = manifest["nodes"][0];
  EXPECT_EQ(beep["name"], "Beep");
  EXPECT_EQ(beep["kind"], "action");
  EXPECT_EQ(beep["placement"], "robot");
  EXPECT_EQ(beep["ports"][0]["name"], "times");
  EXPECT_EQ(beep["ports"][0]["direction"], "input");
  EXPECT_EQ(beep["ports"][0]["type"], "int");
  EXPECT_EQ(beep["ports"][0]["default"], 2);
  EXPECT_EQ(manifest["nodes"][3]["name"], "ScriptedSyncAction");
  EXPECT_EQ(manifest["nodes"][2]["kind"], "condition");
  EXPECT_EQ(manifest["nodes"][1]["stateful"], true);
  bool parallel_seen = false;
  for (const auto& b : manifest["builtins"]) {
    if (b["name"] != "Parallel") continue;
    parallel_seen = true;
    EXPECT_EQ(b["params"][0]["name"], "success");
    EXPECT_EQ(b["params"][0]["default"], -1);
  }
  EXPECT_TRUE(parallel_seen);
  EXPECT_EQ(registry.manifestJson(), registry.manifestJson());  // deterministic
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(ExampleNodes, ThePluginLoadsAndPatrolsBothGoals) {
  NodeRegistry registry;
  registry.loadPlugin(CANOPY_EXAMPLE_PLUGIN);
  registry.loadPlugin(CANOPY_EXAMPLE_PLUGIN);  // a second load is a no-op
  ASSERT_NE(registry.find("MoveTo"), nullptr);
  EXPECT_EQ(registry.find("MoveTo")->source, CANOPY_EXAMPLE_PLUGIN);
  EXPECT_TRUE(registry.find("MoveTo")->stateful);
  EXPECT_EQ(registry.find("BatteryOk")->role, NodeRole::Condition);
  EXPECT_EQ(registry.find("PlanPath")->placement, Placement::Planner);
  EXPECT_EQ(NodeRegistry::global().find("MoveTo"), nullptr);  // not leaked into the global one

  const auto manifest = nlohmann::json::parse(registry.manifestJson());
  EXPECT_EQ(manifest["nodes"][1]["name"], "MoveTo");
  EXPECT_EQ(manifest["nodes"][1]["ports"][2]["direction"], "inout");
  EXPECT_EQ(manifest["nodes"][0]["ports"][1]["default"], 0.2);

  // The whole patrol, in real time (PlanPath's thread needs real time to finish): 0.6 m at
  // 2 m/s, ticked every 20 ms.
  const TreeSpec spec = readTree(readFile(CANOPY_EXAMPLE_DIR "/patrol.tree"));
  TreeOptions options;
  options.registry = &registry;
  Tree tree(spec, options);
  TickLoop loop(tree, 20ms);
  EXPECT_EQ(loop.run(30s), S::Success);
  EXPECT_EQ(tree.blackboard().get<std::int64_t>("i"), 0);  // both legs done: back to the first
  EXPECT_EQ(tree.blackboard().get<Pose2D>("pose").y, 0.2);
  EXPECT_EQ(tree.blackboard().get<std::vector<Pose2D>>("waypoints").size(), 10u);
  EXPECT_GE(tree.clock().now(), 300ms);
}

TEST(ExampleNodes, AnAsynchronousActionWakesTheLoopInsteadOfWaitingForThePeriod) {
  NodeRegistry registry;
  registry.loadPlugin(CANOPY_EXAMPLE_PLUGIN);
  TreeBuilder b;
  b.tickPeriod(10s).slot("goal", Pose2D{1, 1, 0}).slot("plan", ValueType{BaseType::Pose2D, true});
  b.user("root", "PlanPath", {{"goal", "$goal"}, {"waypoints", "$plan"}});
  TreeOptions options;
  options.registry = &registry;  // a real steady clock
  Tree tree(b.build(), options);
  TickLoop loop(tree);
  const auto begin = std::chrono::steady_clock::now();
  EXPECT_EQ(loop.run(30s), S::Success);
  EXPECT_LT(std::chrono::steady_clock::now() - begin, 5s);
  EXPECT_EQ(loop.earlyTicks(), 1u);
  EXPECT_EQ(tree.blackboard().get<std::vector<Pose2D>>("plan").back(), (Pose2D{1, 1, 0}));
}

TEST(ExampleNodes, MoveToDrivesAtItsSpeedOnTheMockClock) {
  NodeRegistry registry;
  registry.loadPlugin(CANOPY_EXAMPLE_PLUGIN);
  MockClock clock;
  TreeBuilder b;
  b.slot("pose", Pose2D{}).slot("goal", Pose2D{3, 4, 0});
  b.user("root", "MoveTo", {{"goal", "$goal"}, {"pose", "$pose"}, {"speed", "1.0"}});
  TreeOptions options;
  options.registry = &registry;
  options.clock = &clock;
  Tree tree(b.build(), options);
  TickLoop loop(tree, 1s);
  EXPECT_EQ(loop.run(), S::Success);
  EXPECT_EQ(clock.now(), 5s);  // 5 m at 1 m/s
  EXPECT_EQ(tree.blackboard().get<Pose2D>("pose"), (Pose2D{3, 4, 0}));
}

TEST(ExampleNodes, AMissingPluginIsAClearError) {
  NodeRegistry registry;
  try {
    registry.loadPlugin("/nonexistent/libnothing.so");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot load plugin"), std::string::npos);
  }
}

}  // namespace
}  // namespace canopy::engine
