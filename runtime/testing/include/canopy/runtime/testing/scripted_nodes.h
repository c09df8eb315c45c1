#pragma once

/// Leaves with scripted behaviour, for engine tests and the conformance suite.
///
/// Each takes a `script` input: one status letter per call — R RUNNING, S SUCCESS, F FAILURE,
/// K SKIPPED — the last letter repeating forever. "RRS" runs two ticks then succeeds; "F" always
/// fails.
///   ScriptedAction     stateful: the script restarts at every start (after IDLE), so a halted
///                      or finished action replays it from the beginning.
///   ScriptedSyncAction synchronous: walks the script across all calls, never restarting.
///   ScriptedCondition  a condition: walks the script across all calls ("SSF": true twice, then
///                      false); only S and F are allowed.
/// All count their calls (ticks), starts and halts.

#include <cstdint>
#include <string>

#include "canopy/runtime/registry.h"

namespace canopy::runtime {
class Tree;
}

namespace canopy::runtime::testing {

struct ScriptCounters {
  std::int64_t ticks = 0;
  std::int64_t starts = 0;
  std::int64_t halts = 0;
};

class ScriptedAction final : public StatefulActionNode {
 public:
  static constexpr std::string_view kScript = "script";
  static constexpr std::string_view kDescription = "Returns the statuses of its script.";
  static PortList providedPorts();
  explicit ScriptedAction(const NodeContext& ctx);

  NodeStatus onStart() override;
  NodeStatus onRunning() override;
  void onHalted() override;
  const ScriptCounters& counters() const { return counters_; }

 private:
  NodeStatus next();
  std::string script_;
  std::size_t position_ = 0;
  ScriptCounters counters_;
};

class ScriptedSyncAction final : public SyncActionNode {
 public:
  static constexpr std::string_view kScript = "script";
  static PortList providedPorts();
  explicit ScriptedSyncAction(const NodeContext& ctx);
  NodeStatus tick() override;
  const ScriptCounters& counters() const { return counters_; }

 private:
  std::string script_;
  std::size_t position_ = 0;
  ScriptCounters counters_;
};

class ScriptedCondition final : public ConditionNode {
 public:
  static constexpr std::string_view kScript = "script";
  static PortList providedPorts();
  explicit ScriptedCondition(const NodeContext& ctx);
  bool check() override;
  const ScriptCounters& counters() const { return counters_; }

 private:
  std::string script_;
  std::size_t position_ = 0;
  ScriptCounters counters_;
};

/// Adds the three types under their class names.
void registerScriptedNodes(NodeRegistry& registry);

/// Counters of the scripted node at `node` of `tree`; nullptr if it is not one.
const ScriptCounters* scriptCounters(const Tree& tree, std::uint32_t node);

}  // namespace canopy::runtime::testing
