#include "canopy/runtime/testing/scripted_nodes.h"

#include <fmt/format.h>

#include <stdexcept>

#include "canopy/runtime/tree.h"

namespace canopy::runtime::testing {

namespace {

std::string checkedScript(const NodeContext& ctx, std::string_view allowed) {
  const std::string script = ctx.input<std::string>("script").get();
  if (script.empty()) throw std::invalid_argument(fmt::format("{}: empty script", ctx.path()));
  for (char c : script) {
    if (allowed.find(c) == std::string_view::npos) {
      throw std::invalid_argument(
          fmt::format("{}: script letter '{}' is not one of {}", ctx.path(), c, allowed));
    }
  }
  return script;
}

NodeStatus letterAt(const std::string& script, std::size_t& position) {
  const char c = script[std::min(position, script.size() - 1)];
  ++position;
  return *statusFromLetter(c);
}

}  // namespace

PortList ScriptedAction::providedPorts() {
  return {inputPort<std::string>(kScript, "status letters, one per tick (R S F K)")};
}

ScriptedAction::ScriptedAction(const NodeContext& ctx) : script_(checkedScript(ctx, "RSFK")) {}

NodeStatus ScriptedAction::next() {
  ++counters_.ticks;
  return letterAt(script_, position_);
}

NodeStatus ScriptedAction::onStart() {
  ++counters_.starts;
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
    : script_(checkedScript(ctx, "SFK")) {}

NodeStatus ScriptedSyncAction::tick() {
  ++counters_.ticks;
  ++counters_.starts;
  return letterAt(script_, position_);
}

PortList ScriptedCondition::providedPorts() {
  return {inputPort<std::string>(kScript, "results, one per call (S true, F false)")};
}

ScriptedCondition::ScriptedCondition(const NodeContext& ctx) : script_(checkedScript(ctx, "SF")) {}

bool ScriptedCondition::check() {
  ++counters_.ticks;
  ++counters_.starts;
  return letterAt(script_, position_) == NodeStatus::Success;
}

void registerScriptedNodes(NodeRegistry& registry) {
  registry.add<ScriptedAction>("ScriptedAction", Placement::Any);
  registry.add<ScriptedSyncAction>("ScriptedSyncAction", Placement::Any);
  registry.add<ScriptedCondition>("ScriptedCondition", Placement::Any);
}

const ScriptCounters* scriptCounters(const Tree& tree, std::uint32_t node) {
  UserNode* user = tree.userNode(node);
  if (auto* a = dynamic_cast<ScriptedAction*>(user)) return &a->counters();
  if (auto* s = dynamic_cast<ScriptedSyncAction*>(user)) return &s->counters();
  if (auto* c = dynamic_cast<ScriptedCondition*>(user)) return &c->counters();
  return nullptr;
}

}  // namespace canopy::runtime::testing
