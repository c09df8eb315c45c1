// Every std.nav node of the canopy_nav_sim plugin, ticked in a tree on a mock clock (no
// stepping thread and no DDS: the nodes catch the simulation up to the tree's clock).

#include <gtest/gtest.h>

#include <map>
#include <thread>

#include "canopy/engine/host_context.h"
#include "canopy/engine/registry.h"
#include "canopy/engine/tree.h"
#include "canopy/format/tree_spec.h"
#include "sim_test_support.h"

namespace canopy::sim {
namespace {

using namespace std::chrono_literals;
using format::NodeStatus;
using format::TreeBuilder;

/// Counts each node's results by its name.
struct ResultCounter final : engine::ExecutionObserver {
  const engine::Tree* tree = nullptr;
  std::map<std::string, std::map<NodeStatus, int>> results;
  void onTicked(std::uint32_t node, NodeStatus result) override {
    if (result != NodeStatus::Running) ++results[std::string(tree->name(node))][result];
  }
  void onHalted(std::uint32_t) override {}
  int count(const std::string& node, NodeStatus s) { return results[node][s]; }
};

class NavNodes : public ::testing::Test {
 protected:
  void SetUp() override { registry_.loadPlugin(CANOPY_NAV_SIM_PLUGIN); }
  void TearDown() override { engine::setHostContext({}); }

  void useRobot(const std::string& robot, const std::string& scenario = {}) {
    engine::HostContext context;
    context.host = robot;
    context.kind = "robot";
    context.settings["sim.world"] = test::sourcePath("examples/maps/lab.world.yaml");
    context.settings["sim.telemetry"] = "off";
    if (!scenario.empty()) context.settings["sim.scenario"] = scratch_.write("s.yaml", scenario);
    engine::setHostContext(context);
  }

  /// Ticks every 50 ms of mock time until the root finishes or `limit` passes.
  NodeStatus run(TreeBuilder& builder, format::Duration limit = 200s) {
    engine::TreeOptions options;
    options.registry = &registry_;
    options.clock = &clock_;
    engine::Tree tree(builder.build(), options);
    counter_.tree = &tree;
    tree.setObserver(&counter_);
    NodeStatus status = NodeStatus::Running;
    const format::Duration end = clock_.now() + limit;
    while (status == NodeStatus::Running && clock_.now() < end) {
      clock_.advance(50ms);
      status = tree.tickOnce();
      // Planning runs on a worker thread in real time: give it a moment.
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    finished_at_ = clock_.now();
    tree.halt();
    return status;
  }

  engine::NodeRegistry registry_;
  engine::MockClock clock_;
  ResultCounter counter_;
  test::ScratchDir scratch_;
  format::Duration finished_at_{0};
};

TEST_F(NavNodes, ThePluginDeclaresTheNavModulesNodes) {
  const std::map<std::string, std::vector<std::string>> expected = {
      {"ComputePathToPose", {"goal", "path"}},
      {"FollowPath", {"path"}},
      {"ClearCostmap", {"map"}},
      {"Spin", {"angle"}},
      {"BackUp", {}},
      {"IsBatteryLow", {"threshold"}},
      {"GoalUpdated", {"goal"}},
      {"GoalReached", {"goal", "tolerance"}}};
  for (const auto& [name, ports] : expected) {
    const engine::NodeTypeInfo* info = registry_.find(name);
    ASSERT_NE(info, nullptr) << name;
    EXPECT_EQ(info->placement, engine::Placement::Robot);
    std::vector<std::string> names;
    for (const auto& p : info->ports) names.push_back(p.name);
    EXPECT_EQ(names, ports) << name;
  }
  EXPECT_EQ(registry_.find("ComputePathToPose")->ports[1].opaque_type, "Path");
}

TEST_F(NavNodes, PlanFollowAndReachTheGoal) {
  useRobot("r1");
  TreeBuilder b("r1");
  b.opaqueSlot("path", "Path");
  b.sequence("root")
      .user("plan", "ComputePathToPose", {{"goal", "(9.0, 1.0, 0.0)"}, {"path", "$path"}})
      .user("follow", "FollowPath", {{"path", "$path"}})
      .user("reached", "GoalReached", {{"goal", "(9.0, 1.0, 0.0)"}})
      .end();
  EXPECT_EQ(run(b), NodeStatus::Success);
  EXPECT_GT(finished_at_, 16s);  // 8 m at 0.5 m/s
  EXPECT_LT(finished_at_, 40s);
}

TEST_F(NavNodes, AFailedPlanClearsTheGlobalCostmapAndRetriesOnce) {
  useRobot("r1");
  TreeBuilder b("r1");
  b.opaqueSlot("path", "Path");
  b.recovery("root", 1)
      .user("plan", "ComputePathToPose", {{"goal", "(5.0, 3.0, 0.0)"}, {"path", "$path"}})
      .reactiveFallback("recover")
      .user("updated", "GoalUpdated", {{"goal", "(5.0, 3.0, 0.0)"}})
      .user("clear", "ClearCostmap", {{"map", "\"global\""}})
      .end()
      .end();
  EXPECT_EQ(run(b), NodeStatus::Failure);  // (5, 3) is inside the table
  EXPECT_EQ(counter_.count("plan", NodeStatus::Failure), 2);
  EXPECT_EQ(counter_.count("updated", NodeStatus::Failure), 1);
  EXPECT_EQ(counter_.count("clear", NodeStatus::Success), 1);
}

TEST_F(NavNodes, GoalUpdatedComparesWithThePlannedGoal) {
  useRobot("r2");
  TreeBuilder b("r2");
  b.opaqueSlot("path", "Path");
  b.sequence("root")
      .user("plan", "ComputePathToPose", {{"goal", "(9.0, 5.0, 0.0)"}, {"path", "$path"}})
      .user("same", "GoalUpdated", {{"goal", "(9.0, 5.0, 0.0)"}})
      .end();
  EXPECT_EQ(run(b), NodeStatus::Failure);
  EXPECT_EQ(counter_.count("same", NodeStatus::Failure), 1);

  TreeBuilder c("r2");
  c.opaqueSlot("path", "Path");
  c.sequence("root")
      .user("plan", "ComputePathToPose", {{"goal", "(9.0, 5.0, 0.0)"}, {"path", "$path"}})
      .user("other", "GoalUpdated", {{"goal", "(1.0, 5.0, 0.0)"}})
      .end();
  EXPECT_EQ(run(c), NodeStatus::Success);
}

/// The paper's recovery tree: back up on a low battery, else clear, spin and succeed.
TreeBuilder recoverTree() {
  TreeBuilder b("r1");
  b.ifThenElse("root")
      .user("low", "IsBatteryLow", {{"threshold", "0.2"}})
      .user("backup", "BackUp")
      .sequence("look")
      .user("clear", "ClearCostmap", {{"map", "\"all\""}})
      .user("spin", "Spin", {{"angle", "3.14"}})
      .end()
      .end();
  return b;
}

TEST_F(NavNodes, RecoverySpinsWhenTheBatteryIsFine) {
  useRobot("r1");
  TreeBuilder b = recoverTree();
  EXPECT_EQ(run(b), NodeStatus::Success);
  EXPECT_EQ(counter_.count("low", NodeStatus::Failure), 1);
  EXPECT_EQ(counter_.count("spin", NodeStatus::Success), 1);
  EXPECT_EQ(counter_.count("backup", NodeStatus::Success), 0);
}

TEST_F(NavNodes, RecoveryBacksUpToTheDockOnALowBattery) {
  useRobot("r1", "events: [ { at: 0.01, type: battery, robot: r1, level: 0.1 } ]");
  TreeBuilder b = recoverTree();
  EXPECT_EQ(run(b), NodeStatus::Success);
  EXPECT_EQ(counter_.count("low", NodeStatus::Success), 1);
  EXPECT_EQ(counter_.count("backup", NodeStatus::Success), 1);
  EXPECT_EQ(counter_.count("spin", NodeStatus::Success), 0);
  EXPECT_GT(finished_at_, 1s);  // it drove: (1, 1) to the dock at (0.5, 0.5)
}

TEST_F(NavNodes, FollowPathFailsWhenBlockedAndClearCostmapRejectsUnknownMaps) {
  useRobot("r1",
           "events: [ { at: 1.0, type: obstacle_add, id: w, shape: rect, min: [2.5, 0.1], "
           "max: [2.9, 2.2] } ]");
  TreeBuilder b("r1");
  b.opaqueSlot("path", "Path");
  b.sequence("root")
      .user("plan", "ComputePathToPose", {{"goal", "(9.0, 1.0, 0.0)"}, {"path", "$path"}})
      .user("follow", "FollowPath", {{"path", "$path"}})
      .end();
  // Planned before the wall appeared: the path goes through it.
  EXPECT_EQ(run(b), NodeStatus::Failure);
  EXPECT_EQ(counter_.count("follow", NodeStatus::Failure), 1);

  TreeBuilder c("r1");
  c.user("clear", "ClearCostmap", {{"map", "\"everything\""}});
  EXPECT_EQ(run(c), NodeStatus::Failure);
}

TEST_F(NavNodes, AMissingWorldSettingIsAClearError) {
  engine::HostContext context;
  context.host = "r1";
  engine::setHostContext(context);
  TreeBuilder b("r1");
  b.user("low", "IsBatteryLow");
  engine::TreeOptions options;
  options.registry = &registry_;
  options.clock = &clock_;
  try {
    engine::Tree tree(b.build(), options);
    FAIL() << "no error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("sim.world"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace canopy::sim
