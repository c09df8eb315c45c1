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
/// All count their calls (ticks), starts and halts. The script is read from the port when it
/// is needed (at every start; the sync nodes when it changes), so it may come from a slot a
/// remote goal fills, as on a robot serving a split program's channel. So an empty script is
/// accepted when the tree is loaded; a node ticked while its script is still empty fails (the
/// engine reports "empty script" once), it never reads a letter that is not there.

#include <cstdint>
#include <string>

#include "canopy/engine/registry.h"
#include "canopy/engine/user_node.h"

namespace canopy::engine {
class Tree;
}

namespace canopy::engine::testing {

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
  InputPort<std::string> port_;
  std::string path_;
  std::string script_;
  std::size_t position_ = 0;
  ScriptCounters counters_;
};

class ScriptedSyncAction final : public SyncActionNode {
 public:
  static constexpr std::string_view kScript = "script";
  static constexpr std::string_view kDescription =
      "Returns the next status of its script on every call (S F K).";
  static PortList providedPorts();
  explicit ScriptedSyncAction(const NodeContext& ctx);
  NodeStatus tick() override;
  const ScriptCounters& counters() const { return counters_; }

 private:
  InputPort<std::string> port_;
  std::string path_;
  std::string script_;
  std::size_t position_ = 0;
  ScriptCounters counters_;
};

class ScriptedCondition final : public ConditionNode {
 public:
  static constexpr std::string_view kScript = "script";
  static constexpr std::string_view kDescription =
      "True (S) or false (F) as the next letter of its script says.";
  static PortList providedPorts();
  explicit ScriptedCondition(const NodeContext& ctx);
  bool check() override;
  const ScriptCounters& counters() const { return counters_; }

 private:
  InputPort<std::string> port_;
  std::string path_;
  std::string script_;
  std::size_t position_ = 0;
  ScriptCounters counters_;
};

/// Adds the three types under their class names.
void registerScriptedNodes(NodeRegistry& registry);

/// The node manifest (registry.h's JSON) of the three types, for `canopy check --nodes` and
/// CompileOptions::nodeManifests, so `.task` programs call them like any user node.
std::string scriptedNodesManifest();

/// Counters of the scripted node at `node` of `tree`; nullptr if it is not one.
const ScriptCounters* scriptCounters(const Tree& tree, std::uint32_t node);

}  // namespace canopy::engine::testing
