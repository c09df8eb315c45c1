#pragma once

#include <chrono>
#include <map>
#include <memory>
#include <ostream>
#include <string>

#include "canopy/engine/registry.h"
#include "canopy/engine/testing/scripted_nodes.h"
#include "canopy/engine/tree.h"
#include "canopy/transport/in_process.h"

namespace canopy::engine {

using namespace canopy::format;

inline void printTo(NodeStatus s, std::ostream* os) {
  *os << toString(s);
}

/// A registry with the scripted leaves, a mock clock and a way to instantiate built specs.
struct EngineFixture {
  NodeRegistry registry;
  MockClock clock;
  std::vector<RuntimeDiagnostic> diagnostics;

  EngineFixture() { testing::registerScriptedNodes(registry); }

  std::unique_ptr<Tree> make(TreeBuilder& builder) { return make(builder.build()); }
  std::unique_ptr<Tree> make(const TreeSpec& spec) {
    TreeOptions options;
    options.registry = &registry;
    options.clock = &clock;
    options.on_diagnostic = [this](const RuntimeDiagnostic& d) { diagnostics.push_back(d); };
    return std::make_unique<Tree>(spec, std::move(options));
  }
};

/// Status of the node with `path` (asserting it exists).
inline NodeStatus statusOf(const Tree& tree, std::string_view path) {
  const std::int32_t node = tree.find(path);
  if (node < 0) throw std::invalid_argument("no node " + std::string(path));
  return tree.status(static_cast<std::uint32_t>(node));
}

inline const testing::ScriptCounters& countersOf(const Tree& tree, std::string_view path) {
  const std::int32_t node = tree.find(path);
  if (node < 0) throw std::invalid_argument("no node " + std::string(path));
  const auto* c = testing::scriptCounters(tree, static_cast<std::uint32_t>(node));
  if (!c) throw std::invalid_argument("not a scripted node " + std::string(path));
  return *c;
}

/// A robot serving `/<name>/go` (one command slot, `a1.n`) with an action that runs `script`:
/// the other end of a `for each` body's `~/go` client.
inline TreeSpec forEachRobot(const std::string& name, const std::string& script) {
  TreeBuilder b(name);
  b.slot("a1.n", std::int64_t{0});
  b.channel("/" + name + "/go", ChannelRole::Server, {"a1.n"}, {});
  b.serverRoot("serve", "/" + name + "/go")
      .user("work", "ScriptedAction", {{"script", "\"" + script + "\""}});
  return b.build();
}

/// A planner whose `for each` robot of type Turtle runs a client of `~/go`.
inline TreeSpec forEachPlanner() {
  TreeBuilder b("tpu");
  b.slot("a1.n", std::int64_t{7});
  b.channel("~/go", ChannelRole::Client, {"a1.n"}, {});
  b.forEach("each", "Turtle").actionClient("go", "~/go").end();
  return b.build();
}

/// A planner whose ForEach reaches the robots of an in-process fleet, and those robots' trees,
/// on one mock clock.
struct FleetFixture : EngineFixture {
  transport::InProcessFleet fleet;
  std::unique_ptr<Tree> planner;
  std::map<std::string, ChannelDirectory> robot_channels;
  std::map<std::string, std::unique_ptr<Tree>> robots;

  void makePlanner(const TreeSpec& spec = forEachPlanner()) {
    TreeOptions o;
    o.registry = &registry;
    o.clock = &clock;
    o.robots = &fleet.directory();
    o.channel_factory = &fleet;
    o.on_diagnostic = [this](const RuntimeDiagnostic& d) { diagnostics.push_back(d); };
    planner = std::make_unique<Tree>(spec, std::move(o));
  }
  Tree& startRobot(const std::string& name, const std::string& script) {
    robot_channels[name] = fleet.serverDirectory({"/" + name + "/go"});
    TreeOptions o;
    o.registry = &registry;
    o.clock = &clock;
    o.channels = &robot_channels[name];
    robots[name] = std::make_unique<Tree>(forEachRobot(name, script), std::move(o));
    return *robots[name];
  }
  /// One round: the planner ticks, then every robot.
  NodeStatus round() {
    const NodeStatus s = planner->tickOnce();
    for (auto& [name, tree] : robots) tree->tickOnce();
    clock.advance(std::chrono::milliseconds(10));
    return s;
  }
  std::vector<std::string> live() const { return planner->instanceRobots(0); }
  /// The planner and robots t1 and t2 (not joined yet), running `t1_script` and `t2_script`.
  void twoRobots(const std::string& t1_script, const std::string& t2_script) {
    makePlanner();
    startRobot("t1", t1_script);
    startRobot("t2", t2_script);
  }
  void joinBoth() {
    fleet.join("Turtle", "t1");
    fleet.join("Turtle", "t2");
  }
};

}  // namespace canopy::engine
