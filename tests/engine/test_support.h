#pragma once

#include <memory>
#include <ostream>
#include <string>

#include "canopy/engine/registry.h"
#include "canopy/engine/testing/scripted_nodes.h"
#include "canopy/engine/tree.h"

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

}  // namespace canopy::engine
