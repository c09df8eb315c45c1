#pragma once

/// The engine: one host's behavior tree, instantiated from a TreeSpec and ticked.
///
/// Everything BehaviorTree.CPP looks up while ticking is resolved here, once: nodes sit in one
/// contiguous array in pre-order (children are index ranges), each node's kind is a byte the
/// tick switch dispatches on, blackboard slots are addresses, expressions are linked bytecode,
/// user nodes are constructed with their ports bound. Ticking allocates nothing and takes no
/// lock (remote channels aside). Exact semantics: docs/semantics.md.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "canopy/engine/blackboard.h"
#include "canopy/engine/clock.h"
#include "canopy/engine/remote_channel.h"
#include "canopy/engine/vocabulary.h"

namespace canopy::engine {

class ChannelFactory;
struct HostContext;
class NodeRegistry;
class RobotDirectory;
class TransitionLog;
class UserNode;
struct PortConstantBase;

/// A problem found while ticking (a division by zero, an index out of range, a malformed
/// message). Reported once per node; the node returns FAILURE each time it happens.
struct RuntimeDiagnostic {
  std::uint32_t node = 0;
  std::string path;
  std::string message;
};

class Tree;

/// Sees every node tick and halt; for tests and tools (the conformance runner, the monitor's
/// tree telemetry), not for production logging (use TransitionLog). Called on the ticking
/// thread.
///
/// Node ids are the host tree's, as in the transition log: an observer of a ForEach instance
/// (onInstanceStarted) sees the instance's nodes under the ids of the body's nodes in the host
/// tree, so robot r's instance of ForEach node f reports its body's root as node f + 1.
class ExecutionObserver {
 public:
  virtual ~ExecutionObserver() = default;
  /// After `node` returned `result` from a tick.
  virtual void onTicked(std::uint32_t node, NodeStatus result) = 0;
  /// `node` was RUNNING and was halted (its halt hook ran); it is IDLE now.
  virtual void onHalted(std::uint32_t node) = 0;
  /// `node`'s status changed: the record a transition log writes (transition_log.h), at the
  /// same moment.
  virtual void onTransition(std::uint32_t node, NodeStatus from, NodeStatus to) {
    (void)node, (void)from, (void)to;
  }
  /// ForEach node `foreach` started robot `robot`'s instance of its body (before its first
  /// tick), or this observer was set on a tree that already had the instance: `instance` is its
  /// tree, whose node j is the host tree's node foreach + 1 + j (its statuses now). The
  /// observer returned sees that instance's ticks, halts and transitions until
  /// onInstanceStopped; nullptr (the default): the instance is not observed, and costs what an
  /// unobserved tree costs. Instances of a ForEach inside the body are announced to that
  /// returned observer. Called when the robot set changes, never per tick.
  virtual ExecutionObserver* onInstanceStarted(std::uint32_t foreach, std::string_view robot,
                                               const Tree& instance) {
    (void)foreach, (void)robot, (void)instance;
    return nullptr;
  }
  /// Robot `robot`'s instance of ForEach node `foreach` was halted (its transitions reported)
  /// and dropped, because the robot left; or another observer replaced this one. The observer
  /// onInstanceStarted returned for it is not called again. Not called when the tree is
  /// destroyed.
  virtual void onInstanceStopped(std::uint32_t foreach, std::string_view robot) {
    (void)foreach, (void)robot;
  }
};

struct TreeOptions {
  /// Where user node types are found; nullptr: NodeRegistry::global().
  const NodeRegistry* registry = nullptr;
  /// The tree's time source; nullptr: a SteadyClock owned by the tree.
  Clock* clock = nullptr;
  /// Endpoints for the spec's channels; required when the spec has channels.
  const ChannelDirectory* channels = nullptr;
  /// Values for slots marked is_parameter, by slot name.
  std::vector<std::pair<std::string, Value>> parameters;
  /// Receives runtime diagnostics; empty: they are written to stderr.
  std::function<void(const RuntimeDiagnostic&)> on_diagnostic;
  /// The live robots for ForEach nodes (robot_directory.h); nullptr: a ForEach sees no robots
  /// and stays RUNNING.
  RobotDirectory* robots = nullptr;
  /// Makes the client endpoints of a ForEach body's `~/...` channels for each robot; required
  /// when `robots` is set and a ForEach body uses channels.
  ChannelFactory* channel_factory = nullptr;
  /// The host this tree runs, as its user nodes see it (NodeContext::host()); nullptr: the
  /// process's context (hostContext()). Must outlive the tree.
  const HostContext* host = nullptr;
};

/// Thrown when a spec cannot be instantiated (bad structure, unknown user node type, port type
/// mismatch, missing channel endpoint). The message names the node path.
struct LoadError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Tree {
 public:
  explicit Tree(const TreeSpec& spec, TreeOptions options = {});
  ~Tree();
  Tree(const Tree&) = delete;
  Tree& operator=(const Tree&) = delete;

  /// Ticks the root and returns its status. The clock is read at most once per tick, when a
  /// node first needs the time. Ticking a tree whose root has
  /// completed starts it again.
  NodeStatus tickOnce();
  /// Halts every running node (their halt hooks run); the tree is IDLE after.
  void halt();

  NodeStatus status() const { return nodes_[0].status; }
  std::uint32_t size() const { return static_cast<std::uint32_t>(nodes_.size()); }
  NodeStatus status(std::uint32_t node) const { return nodes_[node].status; }
  NodeKind kind(std::uint32_t node) const { return nodes_[node].kind; }
  std::string_view name(std::uint32_t node) const;
  std::string path(std::uint32_t node) const;
  std::int32_t parent(std::uint32_t node) const { return parents_[node]; }
  /// Node with this path, or -1 (linear: tools and tests).
  std::int32_t find(std::string_view path) const;
  /// The user node object of a UserNode node, else nullptr.
  UserNode* userNode(std::uint32_t node) const;

  const std::string& host() const { return host_; }
  Duration tickPeriod() const { return tick_period_; }
  Blackboard& blackboard() { return *blackboard_; }
  const Blackboard& blackboard() const { return *blackboard_; }
  /// ForEach node `node`'s instances: the robots (sorted) and, per robot, its instance tree
  /// (node 0 is the body's root). Tools and tests.
  std::vector<std::string> instanceRobots(std::uint32_t node) const;
  const Tree* instance(std::uint32_t node, std::string_view robot) const;
  Clock& clock() { return *clock_; }
  /// Notified by asynchronous nodes and channel arrivals; the tick loop waits on it.
  WakeSignal& wakeSignal() { return *wake_; }
  /// Earliest time a timer node (Timeout, Delay, Sleep, RateController) armed during the last
  /// tick wants to be ticked again; Duration::max() when none.
  Duration nextDeadline() const { return next_deadline_; }
  std::uint64_t tickCount() const { return tick_count_; }
  const std::vector<RuntimeDiagnostic>& diagnostics() const { return diagnostics_; }

  /// Also tells the observer about the ForEach instances the tree has now, and the one it
  /// replaces that they stopped (ExecutionObserver::onInstanceStarted); nullptr: none.
  void setObserver(ExecutionObserver* observer);
  /// Also used by the instances of ForEach nodes: under the body's node ids, each record
  /// marked with the robot's instance (transition_log.h).
  void setTransitionLog(TransitionLog* log);

  /// Bytes owned by the instantiated tree (nodes, names, blackboard, linked code), user node
  /// objects excluded.
  std::size_t footprint() const;

 private:
  /// 40 bytes per node. Parameters are resolved at load; the state fields are kind-specific.
  struct Node {
    NodeKind kind;
    NodeStatus status;
    std::uint8_t flags;
    std::uint8_t option;   ///< A per-kind flag fixed at load (RunOnce then_skip, ...).
    std::uint32_t end;     ///< One past the last descendant.
    std::int32_t a;        ///< First parameter / index (user node, code start, channel).
    std::int32_t b;        ///< Second parameter (code length, failure threshold).
    std::int32_t cursor;   ///< Current child (node index, 0: none) or a counter.
    std::int32_t counter;  ///< Second counter.
    std::int64_t wide;     ///< Duration parameter (ns) or child count.
    std::int64_t time;     ///< Deadline / start time / goal id.
  };
  static_assert(sizeof(Node) == 40);
  union Cell {
    std::int64_t i;
    double f;
    bool b;
    const std::string* s;
  };
  enum class EvalError : std::uint8_t {
    None,
    DivisionByZero,
    ModuloByZero,
    IndexOutOfRange,
    Overflow
  };
  struct ClientState;
  struct ServerState;
  struct ForEachState;
  struct Instance;

  /// A ForEach instance: shares the parent's clock, wake signal, goal ids and log.
  Tree(const TreeSpec& spec, const TreeOptions& options, Tree& parent, std::uint32_t log_offset);
  void build(const TreeSpec& spec, const TreeOptions& options);
  /// `verified_depth` >= 0: the spec's seal vouches for the code and gives its stack depth.
  void linkExpression(const TreeSpec& spec, const NodeSpec& ns, Node& node,
                      std::int32_t verified_depth);
  void createUserNode(const TreeSpec& spec, std::uint32_t index, const NodeRegistry& registry);
  /// `channel_nodes`: the ActionClient and ServerRoot nodes, in order.
  void connectChannels(const TreeSpec& spec, const TreeOptions& options,
                       const std::vector<std::uint32_t>& channel_nodes);
  void prepareForEach(const TreeSpec& spec, std::uint32_t i, const TreeOptions& options);
  /// Brings node i's instances in line with its robot set: starts joined robots' instances,
  /// halts and drops those of robots that left.
  void syncInstances(std::uint32_t i, ForEachState& fs);
  std::unique_ptr<Instance> startInstance(std::uint32_t i, ForEachState& fs,
                                          const std::string& robot);
  /// Whether node i lies inside a ForEach body (a template, never ticked in this tree).
  bool inForEachBody(std::uint32_t i) const;

  NodeStatus tickNode(std::uint32_t i);
  NodeStatus tickSequence(std::uint32_t i, Node& n, bool memory);
  NodeStatus tickFallback(std::uint32_t i, Node& n);
  NodeStatus tickReactive(std::uint32_t i, Node& n, NodeStatus keep_going);
  NodeStatus tickParallel(std::uint32_t i, Node& n);
  NodeStatus tickParallelAll(std::uint32_t i, Node& n);
  NodeStatus tickIfThenElse(std::uint32_t i, Node& n);
  NodeStatus tickWhileDoElse(std::uint32_t i, Node& n);
  NodeStatus tickRecovery(std::uint32_t i, Node& n);
  NodeStatus tickPipeline(std::uint32_t i, Node& n);
  NodeStatus tickRoundRobin(std::uint32_t i, Node& n);
  NodeStatus tickRepeat(std::uint32_t i, Node& n);
  NodeStatus tickRetry(std::uint32_t i, Node& n);
  NodeStatus tickTimeout(std::uint32_t i, Node& n);
  NodeStatus tickDelay(std::uint32_t i, Node& n);
  NodeStatus tickRunOnce(std::uint32_t i, Node& n);
  NodeStatus tickRateController(std::uint32_t i, Node& n);
  NodeStatus tickSleep(Node& n);
  NodeStatus tickExpression(std::uint32_t i, Node& n, bool condition);
  NodeStatus tickUser(std::uint32_t i, Node& n);
  NodeStatus tickActionClient(std::uint32_t i, Node& n);
  NodeStatus tickServerRoot(std::uint32_t i, Node& n);
  NodeStatus tickForEach(std::uint32_t i, Node& n);

  void setStatus(std::uint32_t i, NodeStatus s);
  /// Halts node i if it is RUNNING, then makes it IDLE.
  void resetNode(std::uint32_t i);
  void resetChildren(std::uint32_t i);
  void resetChildrenFrom(std::uint32_t i, std::uint32_t first);
  /// The halt hook of a RUNNING node: stops its running descendants and its own work.
  void haltRunning(std::uint32_t i);
  void noteDeadline(std::int64_t t) {
    if (Duration{t} < next_deadline_) next_deadline_ = Duration{t};
  }
  EvalError evaluate(const Node& n);
  void reportOnce(std::uint32_t i, std::string message);
  void sendGoal(Node& n);

  std::vector<Node> nodes_;
  std::vector<std::int32_t> parents_;
  std::string names_;
  std::vector<std::uint32_t> name_offsets_;  ///< size()+1 entries into names_.
  std::string host_;
  Duration tick_period_{0};

  std::unique_ptr<Blackboard> blackboard_;
  std::byte* arena_ = nullptr;
  std::vector<Instr> code_;           ///< All expressions, linked (slot -> arena offset).
  std::vector<std::string> strings_;  ///< All expressions' string constants.
  /// The `.task` text of each expression, for diagnostics: all in one string (no allocation
  /// per expression at load), found by code start.
  struct SourceRef {
    std::int32_t code_start;
    std::uint32_t offset, size;
  };
  std::vector<SourceRef> sources_;
  std::string source_text_;
  std::vector<Cell> stack_;

  std::vector<std::unique_ptr<UserNode>> users_;
  std::vector<std::unique_ptr<PortConstantBase>> constants_;
  std::vector<std::unique_ptr<ClientState>> clients_;
  std::vector<std::unique_ptr<ServerState>> servers_;
  std::vector<std::unique_ptr<ForEachState>> foreach_;
  const NodeRegistry* registry_ = nullptr;
  /// A ForEach instance logs its transitions under the template's node ids: its node j is
  /// this + j in the parent tree's log.
  std::uint32_t log_offset_ = 0;
  /// A ForEach instance's id in the transition log (TransitionLog::declareInstance), 0 for a
  /// host's own tree.
  std::uint16_t log_instance_ = 0;

  std::unique_ptr<Clock> own_clock_;
  Clock* clock_ = nullptr;
  std::shared_ptr<WakeSignal> wake_;
  std::function<void(const RuntimeDiagnostic&)> on_diagnostic_;
  std::vector<RuntimeDiagnostic> diagnostics_;

  ExecutionObserver* observer_ = nullptr;
  TransitionLog* log_ = nullptr;
  /// The tick's time, read from the clock the first time a node needs it (a clock read costs
  /// about as much as ticking a small tree), then the same for the whole tick.
  std::int64_t now() {
    if (!now_valid_) {
      now_ = clock_->now().count();
      now_valid_ = true;
    }
    return now_;
  }
  std::int64_t now_ = 0;
  bool now_valid_ = false;
  Duration next_deadline_ = Duration::max();
  std::uint64_t tick_count_ = 0;
  std::uint64_t next_goal_id_ = 1;
  /// The root tree's next_goal_id_: ForEach instances draw from it, so a robot that rejoins
  /// never reuses a goal id its server remembers.
  std::uint64_t* goal_ids_ = &next_goal_id_;
  RobotDirectory* robots_ = nullptr;
  ChannelFactory* channel_factory_ = nullptr;
  const HostContext* host_context_ = nullptr;
  /// Node ranges [first, end) of ForEach bodies: templates, not instantiated here.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> templates_;
};

}  // namespace canopy::engine
