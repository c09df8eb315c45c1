#include "canopy/engine/testing/scripted_nodes.h"

#include <fmt/format.h>

#include <stdexcept>

#include "canopy/engine/tree.h"

namespace canopy::engine::testing {

namespace {

/// Checks a script; `empty_ok` while it may still arrive through a channel slot.
std::string checkedScript(const std::string& script, const std::string& path,
                          std::string_view allowed, bool empty_ok) {
  if (script.empty() && !empty_ok)
    throw std::invalid_argument(fmt::format("{}: empty script", path));
  for (char c : script) {
    if (allowed.find(c) == std::string_view::npos) {
      throw std::invalid_argument(
          fmt::format("{}: script letter '{}' is not one of {}", path, c, allowed));
    }
  }
  return script;
}

/// The port's current script; the sync nodes restart it when a new one arrives. An empty one is
/// refused here as at a start: the constructor accepts it (a channel slot may still fill it), so
/// an empty port must not pass as "unchanged" (the tree fuzzer's heap-buffer-overflow,
/// tests/fuzz/regressions/empty-script.tree). The throw makes the node fail, reported once.
void refresh(const InputPort<std::string>& port, const std::string& path, std::string_view allowed,
             std::string& script, std::size_t& position) {
  const std::string& now = port.get();
  if (now == script && !script.empty()) return;
  script = checkedScript(now, path, allowed, false);
  position = 0;
}

/// The letter at `position` (the last one repeating); `script` is never empty here.
NodeStatus letterAt(const std::string& script, std::size_t& position) {
  if (script.empty()) throw std::logic_error("scripted node: no script to read");
  const char c = script[std::min(position, script.size() - 1)];
  ++position;
  return *statusFromLetter(c);
}

}  // namespace

PortList ScriptedAction::providedPorts() {
  return {inputPort<std::string>(kScript, "status letters, one per tick (R S F K)")};
}

ScriptedAction::ScriptedAction(const NodeContext& ctx)
    : port_(ctx.input<std::string>(kScript)),
      path_(ctx.path()),
      script_(checkedScript(port_.get(), path_, "RSFK", true)) {}

NodeStatus ScriptedAction::next() {
  ++counters_.ticks;
  return letterAt(script_, position_);
}

NodeStatus ScriptedAction::onStart() {
  ++counters_.starts;
  script_ = checkedScript(port_.get(), path_, "RSFK", false);
  position_ = 0;
  return next();
}

NodeStatus ScriptedAction::onRunning() {
  return next();
}

void ScriptedAction::onHalted() {
  ++counters_.halts;
}

PortList ScriptedSyncAction::providedPorts() {
  return {inputPort<std::string>(kScript, "status letters, one per call (S F K)")};
}

ScriptedSyncAction::ScriptedSyncAction(const NodeContext& ctx)
    : port_(ctx.input<std::string>(kScript)),
      path_(ctx.path()),
      script_(checkedScript(port_.get(), path_, "SFK", true)) {}

NodeStatus ScriptedSyncAction::tick() {
  refresh(port_, path_, "SFK", script_, position_);
  ++counters_.ticks;
  ++counters_.starts;
  return letterAt(script_, position_);
}

PortList ScriptedCondition::providedPorts() {
  return {inputPort<std::string>(kScript, "results, one per call (S true, F false)")};
}

ScriptedCondition::ScriptedCondition(const NodeContext& ctx)
    : port_(ctx.input<std::string>(kScript)),
      path_(ctx.path()),
      script_(checkedScript(port_.get(), path_, "SF", true)) {}

bool ScriptedCondition::check() {
  refresh(port_, path_, "SF", script_, position_);
  ++counters_.ticks;
  ++counters_.starts;
  return letterAt(script_, position_) == NodeStatus::Success;
}

void registerScriptedNodes(NodeRegistry& registry) {
  registry.add<ScriptedAction>("ScriptedAction", Placement::Any);
  registry.add<ScriptedSyncAction>("ScriptedSyncAction", Placement::Any);
  registry.add<ScriptedCondition>("ScriptedCondition", Placement::Any);
}

std::string scriptedNodesManifest() {
  NodeRegistry registry;
  registerScriptedNodes(registry);
  return registry.manifestJson();
}

const ScriptCounters* scriptCounters(const Tree& tree, std::uint32_t node) {
  UserNode* user = tree.userNode(node);
  if (auto* a = dynamic_cast<ScriptedAction*>(user)) return &a->counters();
  if (auto* s = dynamic_cast<ScriptedSyncAction*>(user)) return &s->counters();
  if (auto* c = dynamic_cast<ScriptedCondition*>(user)) return &c->counters();
  return nullptr;
}

}  // namespace canopy::engine::testing
