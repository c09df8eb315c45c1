#include "canopy/engine/tree.h"

#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "canopy/engine/registry.h"
#include "canopy/engine/robot_directory.h"
#include "canopy/engine/transition_log.h"
#include "canopy/engine/user_node.h"
#include "canopy/format/channel_names.h"
#include "canopy/format/detail/expression_detail.h"
#include "canopy/format/detail/spec_check.h"

namespace canopy::engine {

namespace {

// Node::flags bits. Halting clears the first three; kReported and kDone outlive a halt.
constexpr std::uint8_t kAllSkipped = 1;  // no child has returned anything but SKIPPED yet
constexpr std::uint8_t kArmed = 2;       // Timeout/Delay: the deadline in Node::time is set
constexpr std::uint8_t kFirst = 4;       // RateController: the next tick starts the child
constexpr std::uint8_t kReported = 8;    // a runtime diagnostic was reported for this node
constexpr std::uint8_t kDone = 16;       // RunOnce: the child has completed once
constexpr std::uint8_t kClearedByHalt = kAllSkipped | kArmed | kFirst;

std::int32_t clampCount(std::int64_t v) {
  if (v < 0) return -1;
  return static_cast<std::int32_t>(
      std::min<std::int64_t>(v, std::numeric_limits<std::int32_t>::max()));
}

}  // namespace

struct Tree::ClientState {
  ActionClientEndpoint* endpoint = nullptr;
  std::vector<std::int32_t> command_slots;
  std::vector<std::int32_t> state_slots;
  std::string name;
  ReplyMessage reply;
};

struct Tree::ServerState {
  ActionServerEndpoint* endpoint = nullptr;
  std::vector<std::int32_t> command_slots;
  std::vector<std::int32_t> state_slots;
  std::string name;
  GoalMessage goal;
};

/// One robot's instance of a ForEach body.
struct Tree::Instance {
  std::string robot;
  std::vector<std::unique_ptr<ActionClientEndpoint>> endpoints;
  ChannelDirectory channels;
  std::unique_ptr<Tree> tree;
  NodeStatus result = NodeStatus::Idle;  ///< SUCCESS/FAILURE once the instance finished.
};

struct Tree::ForEachState {
  std::string type;
  std::uint32_t log_node = 0;  ///< The ForEach node's id in the transition log.
  TreeSpec body;  ///< The body as a tree of its own: every slot and expression, its channels.
  RobotSet* set = nullptr;
  std::uint64_t wake_id = 0;
  std::uint64_t seen = ~std::uint64_t{0};            ///< The set's version the instances reflect.
  std::vector<std::unique_ptr<Instance>> instances;  ///< Sorted by robot.
  std::vector<std::string> names;                    ///< Scratch for RobotSet::take.
  ForEachState() = default;
  ForEachState(const ForEachState&) = delete;
  ForEachState& operator=(const ForEachState&) = delete;
  ~ForEachState() {
    if (set && wake_id) set->removeWakeCallback(wake_id);
  }
};

Tree::Tree(const TreeSpec& spec, TreeOptions options) {
  try {
    build(spec, options);
  } catch (const SpecError& e) {
    throw LoadError(e.what());
  }
}

Tree::Tree(const TreeSpec& spec, const TreeOptions& options, Tree& parent,
           std::uint32_t log_offset) {
  log_ = parent.log_;
  goal_ids_ = parent.goal_ids_;
  wake_ = parent.wake_;
  log_offset_ = log_offset;
  try {
    build(spec, options);
  } catch (const SpecError& e) {
    throw LoadError(e.what());
  }
}

Tree::~Tree() = default;

void Tree::setObserver(ExecutionObserver* observer) {
  if (observer == observer_) return;
  for (const auto& fs : foreach_) {
    for (const auto& inst : fs->instances) {
      if (observer_) {
        inst->tree->setObserver(nullptr);
        observer_->onInstanceStopped(fs->log_node, inst->robot);
      }
      if (observer) {
        inst->tree->setObserver(
            observer->onInstanceStarted(fs->log_node, inst->robot, *inst->tree));
      }
    }
  }
  observer_ = observer;
}

void Tree::setTransitionLog(TransitionLog* log) {
  log_ = log;
  for (const auto& fs : foreach_) {
    for (const auto& inst : fs->instances) {
      inst->tree->setTransitionLog(log);
      inst->tree->log_instance_ =
          log ? log->declareInstance(clock_->now().count(), fs->log_node, inst->robot) : 0;
    }
  }
}

void Tree::build(const TreeSpec& spec, const TreeOptions& options) {
  // A spec readTree or TreeBuilder checked, unchanged since, is not checked again.
  const bool sealed = spec.seal.covers(spec);
  if (!sealed) format::detail::checkStructure(spec, false);
  host_ = spec.host;
  tick_period_ = spec.tick_period;
  if (options.clock) {
    clock_ = options.clock;
  } else {
    own_clock_ = std::make_unique<SteadyClock>();
    clock_ = own_clock_.get();
  }
  if (!wake_) wake_ = std::make_shared<WakeSignal>();
  on_diagnostic_ = options.on_diagnostic;
  registry_ = options.registry;
  robots_ = options.robots;
  channel_factory_ = options.channel_factory;
  host_context_ = options.host ? options.host : &hostContext();

  blackboard_ = std::make_unique<Blackboard>(spec.blackboard);
  arena_ = blackboard_->base();
  for (const auto& [name, value] : options.parameters) {
    const std::int32_t slot = spec.blackboard.find(name);
    if (slot < 0 || !spec.blackboard.slots[static_cast<std::size_t>(slot)].is_parameter) {
      throw LoadError(fmt::format("'{}' is not a parameter of the tree of host '{}'", name, host_));
    }
    blackboard_->assign(slot, value);
  }

  const std::size_t n = spec.nodes.size();
  nodes_.resize(n);
  parents_.resize(n);
  name_offsets_.resize(n + 1);
  std::size_t name_bytes = 0;
  for (const NodeSpec& ns : spec.nodes) name_bytes += ns.name.size();
  names_.reserve(name_bytes);

  {
    std::size_t code = 0, strings = 0, source = 0;
    for (const Expression& e : spec.expressions) {
      code += e.code.size();
      strings += e.strings.size();
      source += e.source.size();
    }
    code_.reserve(code);
    strings_.reserve(strings);
    source_text_.reserve(source);
    sources_.reserve(spec.expressions.size());
  }
  std::vector<std::uint32_t> open;
  open.reserve(64);
  // The nodes the later passes need, found in this one: most nodes need none of them.
  std::vector<std::uint32_t> foreach_nodes, user_nodes, channel_nodes;
  for (std::uint32_t i = 0; i < n; ++i) {
    const NodeSpec& ns = spec.nodes[i];
    while (!open.empty() && spec.nodes[open.back()].end <= i) open.pop_back();
    parents_[i] = open.empty() ? -1 : static_cast<std::int32_t>(open.back());
    open.push_back(i);
    name_offsets_[i] = static_cast<std::uint32_t>(names_.size());
    names_ += ns.name;

    Node& node = nodes_[i];
    node = Node{ns.kind, NodeStatus::Idle, 0, 0, ns.end, 0, 0, 0, 0, 0, 0};
    switch (ns.kind) {
      case NodeKind::Parallel: {
        const std::int64_t children = format::detail::childCount(spec, i);
        node.a = static_cast<std::int32_t>(format::detail::resolveThreshold(ns.count, children));
        node.b = static_cast<std::int32_t>(format::detail::resolveThreshold(ns.count2, children));
        node.option = ns.count < 0 ? 1 : 0;
        node.wide = children;
        break;
      }
      case NodeKind::ParallelAll: {
        const std::int64_t children = format::detail::childCount(spec, i);
        node.a = static_cast<std::int32_t>(format::detail::resolveThreshold(ns.count, children));
        node.wide = children;
        break;
      }
      case NodeKind::RoundRobin:
        node.wide = format::detail::childCount(spec, i);
        break;
      case NodeKind::Recovery:
      case NodeKind::Repeat:
      case NodeKind::RetryUntilSuccessful:
        node.a = clampCount(ns.count);
        break;
      case NodeKind::Timeout:
      case NodeKind::Delay:
      case NodeKind::RateController:
      case NodeKind::Sleep:
        node.wide = ns.duration.count();
        break;
      case NodeKind::RunOnce:
        node.option = ns.flag ? 1 : 0;
        break;
      case NodeKind::Script:
      case NodeKind::Condition:
        linkExpression(spec, ns, node,
                       sealed ? spec.seal.depth(static_cast<std::size_t>(ns.expression)) : -1);
        break;
      case NodeKind::ForEach:
        foreach_nodes.push_back(i);
        break;
      case NodeKind::UserNode:
        user_nodes.push_back(i);
        break;
      case NodeKind::ActionClient:
      case NodeKind::ServerRoot:
        channel_nodes.push_back(i);
        break;
      default:
        break;
    }
  }
  name_offsets_[n] = static_cast<std::uint32_t>(names_.size());
  if (stack_.empty()) stack_.resize(1);

  for (const std::uint32_t i : foreach_nodes) {
    if (!inForEachBody(i)) {
      templates_.emplace_back(i + 1, spec.nodes[i].end);
      prepareForEach(spec, i, options);
    }
  }
  const NodeRegistry& registry = options.registry ? *options.registry : NodeRegistry::global();
  for (const std::uint32_t i : user_nodes) {
    if (!inForEachBody(i)) createUserNode(spec, i, registry);
  }
  connectChannels(spec, options, channel_nodes);
}

bool Tree::inForEachBody(std::uint32_t i) const {
  for (const auto& [first, end] : templates_) {
    if (i >= first && i < end) return true;
  }
  return false;
}

void Tree::prepareForEach(const TreeSpec& spec, std::uint32_t i, const TreeOptions& options) {
  auto fs = std::make_unique<ForEachState>();
  const NodeSpec& self = spec.nodes[i];
  fs->type = self.userType();
  TreeSpec& body = fs->body;
  body.host = spec.host;
  body.tick_period = spec.tick_period;
  body.blackboard = spec.blackboard;
  body.expressions = spec.expressions;
  std::vector<std::int32_t> remap(spec.channels.size(), -1);
  const std::uint32_t first = i + 1;
  body.nodes.reserve(self.end - first);
  for (std::uint32_t j = first; j < self.end; ++j) {
    NodeSpec ns = spec.nodes[j];
    ns.end -= first;
    if (kindInfo(ns.kind).uses_channel) {
      auto& to = remap[static_cast<std::size_t>(ns.channel)];
      if (to < 0) {
        const ChannelSpec& ch = spec.channels[static_cast<std::size_t>(ns.channel)];
        if (ch.role != ChannelRole::Client || !ch.name.starts_with('~')) {
          throw LoadError(
              fmt::format("{}: channel '{}' inside `for each` must be a client of "
                          "the robot's own channel (`~/...`)",
                          path(j), ch.name));
        }
        to = static_cast<std::int32_t>(body.channels.size());
        body.channels.push_back(ch);
      }
      ns.channel = to;
    }
    body.nodes.push_back(std::move(ns));
  }
  if (options.robots) {
    if (!body.channels.empty() && !options.channel_factory) {
      throw LoadError(
          fmt::format("{}: `for each` needs TreeOptions::channel_factory for its "
                      "robots' channels",
                      path(i)));
    }
    fs->set = &options.robots->robots(fs->type);
    fs->wake_id = fs->set->addWakeCallback([signal = wake_] { signal->notify(); });
  }
  fs->log_node = log_offset_ + i;
  nodes_[i].a = static_cast<std::int32_t>(foreach_.size());
  foreach_.push_back(std::move(fs));
}

std::unique_ptr<Tree::Instance> Tree::startInstance(std::uint32_t i, ForEachState& fs,
                                                    const std::string& robot) {
  auto inst = std::make_unique<Instance>();
  inst->robot = robot;
  for (const ChannelSpec& ch : fs.body.channels) {
    inst->endpoints.push_back(
        channel_factory_->makeClient(format::robotChannelName(ch.name, robot)));
    inst->channels.addClient(ch.name, *inst->endpoints.back());
  }
  TreeOptions o;
  o.registry = registry_;
  o.clock = clock_;
  o.channels = &inst->channels;
  o.robots = robots_;
  o.channel_factory = channel_factory_;
  o.host = host_context_;
  o.on_diagnostic = [this, i, robot](const RuntimeDiagnostic& d) {
    RuntimeDiagnostic p{i + 1 + d.node, fmt::format("{}[{}]/{}", path(i), robot, d.path),
                        d.message};
    if (on_diagnostic_) {
      on_diagnostic_(p);
    } else {
      fmt::print(stderr, "canopy: {}: {}: {}\n", host_, p.path, p.message);
    }
    diagnostics_.push_back(std::move(p));
  };
  inst->tree.reset(new Tree(fs.body, o, *this, log_offset_ + i + 1));
  for (const auto& cs : inst->tree->clients_) cs->name = format::robotChannelName(cs->name, robot);
  // Its transitions carry the instance, so the log says which robot they are about.
  if (log_) inst->tree->log_instance_ = log_->declareInstance(now(), fs.log_node, robot);
  if (observer_) [[unlikely]]
    inst->tree->observer_ = observer_->onInstanceStarted(fs.log_node, robot, *inst->tree);
  return inst;
}

void Tree::syncInstances(std::uint32_t i, ForEachState& fs) {
  fs.seen = fs.set->take(fs.names);
  std::vector<std::unique_ptr<Instance>> next;
  next.reserve(fs.names.size());
  std::size_t k = 0;
  auto stop = [&](Instance& inst) {
    inst.tree->halt();
    if (observer_) [[unlikely]] {
      inst.tree->setObserver(nullptr);
      observer_->onInstanceStopped(fs.log_node, inst.robot);
    }
  };
  for (const std::string& robot : fs.names) {
    while (k < fs.instances.size() && fs.instances[k]->robot < robot) stop(*fs.instances[k++]);
    if (k < fs.instances.size() && fs.instances[k]->robot == robot) {
      next.push_back(std::move(fs.instances[k++]));
      continue;
    }
    try {
      next.push_back(startInstance(i, fs, robot));
    } catch (const std::exception& e) {
      // Not retried until the set changes again; the other robots carry on.
      nodes_[i].flags &= static_cast<std::uint8_t>(~kReported);
      reportOnce(i, fmt::format("robot '{}' not started: {}", robot, e.what()));
    }
  }
  while (k < fs.instances.size()) stop(*fs.instances[k++]);
  fs.instances = std::move(next);
}

NodeStatus Tree::tickForEach(std::uint32_t i, Node& n) {
  ForEachState& fs = *foreach_[static_cast<std::size_t>(n.a)];
  if (fs.set && fs.set->changed(fs.seen)) [[unlikely]]
    syncInstances(i, fs);
  if (fs.instances.empty()) return NodeStatus::Running;
  bool running = false;
  bool failed = false;
  for (const auto& inst : fs.instances) {
    if (inst->result != NodeStatus::Success && inst->result != NodeStatus::Failure) {
      const NodeStatus s = inst->tree->tickOnce();
      noteDeadline(inst->tree->nextDeadline().count());
      inst->result = s == NodeStatus::Skipped ? NodeStatus::Success : s;
      running |= s == NodeStatus::Running;
    }
    failed |= inst->result == NodeStatus::Failure;
  }
  if (running) return NodeStatus::Running;
  for (const auto& inst : fs.instances) {
    inst->tree->halt();
    inst->result = NodeStatus::Idle;
  }
  return failed ? NodeStatus::Failure : NodeStatus::Success;
}

std::vector<std::string> Tree::instanceRobots(std::uint32_t node) const {
  std::vector<std::string> out;
  if (nodes_[node].kind != NodeKind::ForEach) return out;
  for (const auto& inst : foreach_[static_cast<std::size_t>(nodes_[node].a)]->instances)
    out.push_back(inst->robot);
  return out;
}

const Tree* Tree::instance(std::uint32_t node, std::string_view robot) const {
  if (nodes_[node].kind != NodeKind::ForEach) return nullptr;
  for (const auto& inst : foreach_[static_cast<std::size_t>(nodes_[node].a)]->instances) {
    if (inst->robot == robot) return inst->tree.get();
  }
  return nullptr;
}

void Tree::linkExpression(const TreeSpec& spec, const NodeSpec& ns, Node& node,
                          std::int32_t verified_depth) {
  const Expression& e = spec.expressions[static_cast<std::size_t>(ns.expression)];
  thread_local std::vector<std::int32_t> widths;  // scratch, reused across expressions
  int depth = verified_depth;
  if (depth < 0) {
    const ExpressionUse use =
        ns.kind == NodeKind::Condition ? ExpressionUse::Condition : ExpressionUse::Script;
    try {
      depth = format::detail::verifyExpression(e, spec.blackboard, use, &widths);
    } catch (const SpecError& error) {
      throw LoadError(fmt::format("node '{}': {}", ns.name, error.what()));
    }
  }
  if (stack_.size() < static_cast<std::size_t>(depth))
    stack_.resize(static_cast<std::size_t>(depth));
  node.a = static_cast<std::int32_t>(code_.size());
  node.b = static_cast<std::int32_t>(e.code.size());
  const auto string_base = static_cast<std::int32_t>(strings_.size());
  strings_.insert(strings_.end(), e.strings.begin(), e.strings.end());
  if (!e.source.empty()) {
    sources_.push_back({node.a, static_cast<std::uint32_t>(source_text_.size()),
                        static_cast<std::uint32_t>(e.source.size())});
    source_text_ += e.source;
  }
  for (std::size_t pc = 0; pc < e.code.size(); ++pc) {
    Instr in = e.code[pc];
    // Slot operands become arena offsets; the slot's base type rides along so int ops can
    // tell durations (std::chrono) from plain integers and array ops know their elements.
    switch (format::instructionInfo(in.op).operand) {
      case format::Operand::String:
        in.arg += string_base;
        break;
      case format::Operand::ScalarSlot:
      case format::Operand::ElementSlot:
      case format::Operand::ArraySlot:
        in.slot_base = spec.blackboard.slots[static_cast<std::size_t>(in.arg)].type.base;
        in.arg = static_cast<std::int32_t>(blackboard_->offset(in.arg));
        break;
      case format::Operand::ArrayPair:
        // Verified like every instruction: its source slot is part of an expression's shape
        // and of the seal's fingerprint (tree_spec.cpp).
        in.slot_base = spec.blackboard.slots[static_cast<std::size_t>(in.arg)].type.base;
        in.arg = static_cast<std::int32_t>(blackboard_->offset(in.arg));
        in.imm = static_cast<std::int64_t>(blackboard_->offset(static_cast<std::int32_t>(in.imm)));
        break;
      case format::Operand::None:
        if (in.op == Op::Pop) in.arg = widths[pc];
        break;
      case format::Operand::Bool:
      case format::Operand::Int:
      case format::Operand::Float:
      case format::Operand::Field:
      case format::Operand::Jump:
        break;
    }
    code_.push_back(in);
  }
}

void Tree::createUserNode(const TreeSpec& spec, std::uint32_t index, const NodeRegistry& registry) {
  const NodeSpec& ns = spec.nodes[index];
  const NodeTypeInfo* type = registry.find(ns.userType());
  if (!type) {
    throw LoadError(
        fmt::format("{}: unknown node type '{}' (not registered)", path(index), ns.userType()));
  }
  for (const PortBinding& b : ns.ports()) {
    bool declared = false;
    for (const PortInfo& p : type->ports) declared |= p.name == b.port;
    if (!declared) {
      throw LoadError(fmt::format("{}: '{}' is not a port of {}", path(index), b.port, type->name));
    }
  }
  NodeContext ctx({*blackboard_, ns, type->ports, constants_, *clock_, *host_context_, wake_,
                   [](const void* tree, std::uint32_t node) {
                     return static_cast<const Tree*>(tree)->path(node);
                   },
                   this, index});
  try {
    nodes_[index].a = static_cast<std::int32_t>(users_.size());
    users_.push_back(type->factory(ctx));
    // A stateful action keeps a finished result until it is reset (tickUser); a sync action and
    // a condition are called on every tick, as in BT.CPP.
    nodes_[index].option = dynamic_cast<StatefulActionNode*>(users_.back().get()) ? 1 : 0;
  } catch (const std::invalid_argument& e) {
    throw LoadError(e.what());
  } catch (const SpecError& e) {
    throw LoadError(fmt::format("{}: {}", path(index), e.what()));
  }
}

void Tree::connectChannels(const TreeSpec& spec, const TreeOptions& options,
                           const std::vector<std::uint32_t>& channel_nodes) {
  for (const std::uint32_t i : channel_nodes) {
    const NodeSpec& ns = spec.nodes[i];
    if (inForEachBody(i)) continue;
    const ChannelSpec& ch = spec.channels[static_cast<std::size_t>(ns.channel)];
    auto wake = [signal = wake_] { signal->notify(); };
    if (ns.kind == NodeKind::ActionClient) {
      ActionClientEndpoint* ep = options.channels ? options.channels->client(ch.name) : nullptr;
      if (!ep)
        throw LoadError(fmt::format("{}: no client endpoint for channel '{}'", path(i), ch.name));
      ep->setWakeCallback(wake);
      auto state = std::make_unique<ClientState>();
      state->endpoint = ep;
      state->command_slots = ch.command_slots;
      state->state_slots = ch.state_slots;
      state->name = ch.name;
      nodes_[i].a = static_cast<std::int32_t>(clients_.size());
      clients_.push_back(std::move(state));
    } else {
      ActionServerEndpoint* ep = options.channels ? options.channels->server(ch.name) : nullptr;
      if (!ep)
        throw LoadError(fmt::format("{}: no server endpoint for channel '{}'", path(i), ch.name));
      ep->setWakeCallback(wake);
      auto state = std::make_unique<ServerState>();
      state->endpoint = ep;
      state->command_slots = ch.command_slots;
      state->state_slots = ch.state_slots;
      state->name = ch.name;
      nodes_[i].a = static_cast<std::int32_t>(servers_.size());
      servers_.push_back(std::move(state));
    }
  }
}

std::string_view Tree::name(std::uint32_t node) const {
  return std::string_view(names_).substr(name_offsets_[node],
                                         name_offsets_[node + 1] - name_offsets_[node]);
}

std::string Tree::path(std::uint32_t node) const {
  std::vector<std::uint32_t> chain;
  for (std::int32_t n = static_cast<std::int32_t>(node); n >= 0;
       n = parents_[static_cast<std::size_t>(n)]) {
    chain.push_back(static_cast<std::uint32_t>(n));
  }
  std::string out;
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
    if (!out.empty()) out += '/';
    out += name(*it);
  }
  return out;
}

std::int32_t Tree::find(std::string_view wanted) const {
  for (std::uint32_t i = 0; i < size(); ++i) {
    if (path(i) == wanted) return static_cast<std::int32_t>(i);
  }
  return -1;
}

UserNode* Tree::userNode(std::uint32_t node) const {
  if (nodes_[node].kind != NodeKind::UserNode) return nullptr;
  return users_[static_cast<std::size_t>(nodes_[node].a)].get();
}

std::size_t Tree::footprint() const {
  return sizeof(Tree) + nodes_.capacity() * sizeof(Node) +
         parents_.capacity() * sizeof(std::int32_t) + names_.capacity() +
         name_offsets_.capacity() * sizeof(std::uint32_t) + blackboard_->footprint() +
         code_.capacity() * sizeof(Instr) + stack_.capacity() * sizeof(Cell) +
         users_.capacity() * sizeof(void*);
}

NodeStatus Tree::tickOnce() {
  now_valid_ = false;
  next_deadline_ = Duration::max();
  ++tick_count_;
  // The root keeps its final status for status(); a new run starts from IDLE, so a leaf that
  // keeps a finished result (a stateful action, Sleep) at the root runs again, as BT.CPP's
  // tickOnce() resets a finished root.
  const Node& root = nodes_[0];
  if (isCompleted(root.status) && ((root.kind == NodeKind::UserNode && root.option) ||
                                   root.kind == NodeKind::Sleep)) [[unlikely]]
    resetNode(0);
  return tickNode(0);
}

void Tree::halt() {
  now_valid_ = false;  // not in a tick of this tree: the time cached by its last tick is stale
  resetNode(0);
}

// ---------------------------------------------------------------------------------------------
// Status changes, halting and resetting.

void Tree::setStatus(std::uint32_t i, NodeStatus s) {
  Node& n = nodes_[i];
  if (n.status == s) return;
  if (log_) [[unlikely]]
    log_->append(now(), i + log_offset_, n.status, s, log_instance_);
  if (observer_) [[unlikely]]
    observer_->onTransition(i + log_offset_, n.status, s);
  n.status = s;
}

void Tree::resetNode(std::uint32_t i) {
  if (nodes_[i].status == NodeStatus::Running) haltRunning(i);
  setStatus(i, NodeStatus::Idle);
}

void Tree::resetChildren(std::uint32_t i) {
  const std::uint32_t end = nodes_[i].end;
  for (std::uint32_t c = i + 1; c < end; c = nodes_[c].end) resetNode(c);
}

void Tree::resetChildrenFrom(std::uint32_t i, std::uint32_t first) {
  const std::uint32_t end = nodes_[i].end;
  for (std::uint32_t c = first; c < end; c = nodes_[c].end) resetNode(c);
}

void Tree::haltRunning(std::uint32_t i) {
  Node& n = nodes_[i];
  switch (n.kind) {
    case NodeKind::UserNode:
      try {
        users_[static_cast<std::size_t>(n.a)]->onHalted();
      } catch (const std::exception& e) {
        reportOnce(i, fmt::format("the node threw while halted: {}", e.what()));
      }
      break;
    case NodeKind::ActionClient: {
      ClientState& cs = *clients_[static_cast<std::size_t>(n.a)];
      if (log_) [[unlikely]]
        log_->message(now(), MessageEvent::SentCommand,
                      static_cast<std::uint8_t>(GoalMessageKind::Cancel), cs.name,
                      static_cast<std::uint64_t>(n.time), i + log_offset_, log_instance_);
      cs.endpoint->send(
          GoalMessage{static_cast<std::uint64_t>(n.time), GoalMessageKind::Cancel, {}});
      break;
    }
    case NodeKind::ForEach:
      for (const auto& inst : foreach_[static_cast<std::size_t>(n.a)]->instances) {
        inst->tree->halt();
        inst->result = NodeStatus::Idle;
      }
      break;
    case NodeKind::ServerRoot: {
      resetChildren(i);
      if (n.cursor) {
        ServerState& ss = *servers_[static_cast<std::size_t>(n.a)];
        ss.endpoint->send(ReplyMessage{static_cast<std::uint64_t>(n.time), ReplyKind::Failed, {}});
      }
      break;
    }
    default:
      resetChildren(i);
      break;
  }
  n.cursor = 0;
  n.counter = 0;
  n.flags &= static_cast<std::uint8_t>(~kClearedByHalt);
  if (observer_) observer_->onHalted(i + log_offset_);
}

// ---------------------------------------------------------------------------------------------
// Ticking.

NodeStatus Tree::tickNode(std::uint32_t i) {
  Node& n = nodes_[i];
  NodeStatus s = NodeStatus::Failure;
  switch (n.kind) {
    case NodeKind::Sequence:
      s = tickSequence(i, n, false);
      break;
    case NodeKind::SequenceWithMemory:
      s = tickSequence(i, n, true);
      break;
    case NodeKind::ReactiveSequence:
      s = tickReactive(i, n, NodeStatus::Success);
      break;
    case NodeKind::Fallback:
      s = tickFallback(i, n);
      break;
    case NodeKind::ReactiveFallback:
      s = tickReactive(i, n, NodeStatus::Failure);
      break;
    case NodeKind::Parallel:
      s = tickParallel(i, n);
      break;
    case NodeKind::ParallelAll:
      s = tickParallelAll(i, n);
      break;
    case NodeKind::IfThenElse:
      s = tickIfThenElse(i, n);
      break;
    case NodeKind::WhileDoElse:
      s = tickWhileDoElse(i, n);
      break;
    case NodeKind::Recovery:
      s = tickRecovery(i, n);
      break;
    case NodeKind::PipelineSequence:
      s = tickPipeline(i, n);
      break;
    case NodeKind::RoundRobin:
      s = tickRoundRobin(i, n);
      break;
    case NodeKind::Inverter:
    case NodeKind::ForceSuccess:
    case NodeKind::ForceFailure: {
      s = tickNode(i + 1);
      if (s == NodeStatus::Success || s == NodeStatus::Failure) {
        resetNode(i + 1);
        if (n.kind == NodeKind::Inverter) {
          s = s == NodeStatus::Success ? NodeStatus::Failure : NodeStatus::Success;
        } else {
          s = n.kind == NodeKind::ForceSuccess ? NodeStatus::Success : NodeStatus::Failure;
        }
      }
      break;
    }
    case NodeKind::Repeat:
      s = tickRepeat(i, n);
      break;
    case NodeKind::RetryUntilSuccessful:
      s = tickRetry(i, n);
      break;
    case NodeKind::KeepRunningUntilFailure:
      s = tickNode(i + 1);
      if (s == NodeStatus::Success || s == NodeStatus::Failure) resetNode(i + 1);
      if (s == NodeStatus::Success) s = NodeStatus::Running;
      break;
    case NodeKind::Timeout:
      s = tickTimeout(i, n);
      break;
    case NodeKind::Delay:
      s = tickDelay(i, n);
      break;
    case NodeKind::RunOnce:
      s = tickRunOnce(i, n);
      break;
    case NodeKind::RateController:
      s = tickRateController(i, n);
      break;
    case NodeKind::AlwaysSuccess:
      s = NodeStatus::Success;
      break;
    case NodeKind::AlwaysFailure:
      s = NodeStatus::Failure;
      break;
    case NodeKind::Script:
      s = tickExpression(i, n, false);
      break;
    case NodeKind::Condition:
      s = tickExpression(i, n, true);
      break;
    case NodeKind::Sleep:
      s = tickSleep(n);
      break;
    case NodeKind::UserNode:
      s = tickUser(i, n);
      break;
    case NodeKind::ActionClient:
      s = tickActionClient(i, n);
      break;
    case NodeKind::ServerRoot:
      s = tickServerRoot(i, n);
      break;
    case NodeKind::ForEach:
      s = tickForEach(i, n);
      break;
  }
  if (observer_) [[unlikely]]
    observer_->onTicked(i + log_offset_, s);
  setStatus(i, s);
  return s;
}

NodeStatus Tree::tickSequence(std::uint32_t i, Node& n, bool memory) {
  if (n.status != NodeStatus::Running) n.flags |= kAllSkipped;
  std::uint32_t c = n.cursor ? static_cast<std::uint32_t>(n.cursor) : i + 1;
  while (c < n.end) {
    const NodeStatus s = tickNode(c);
    if (s != NodeStatus::Skipped && s != NodeStatus::Running)
      n.flags &= static_cast<std::uint8_t>(~kAllSkipped);
    if (s == NodeStatus::Running) {
      n.cursor = static_cast<std::int32_t>(c);
      return s;
    }
    if (s == NodeStatus::Failure) {
      if (memory) {
        resetChildrenFrom(i, c);
        n.cursor = static_cast<std::int32_t>(c);
      } else {
        resetChildren(i);
        n.cursor = 0;
      }
      return s;
    }
    c = nodes_[c].end;
  }
  resetChildren(i);
  n.cursor = 0;
  return (n.flags & kAllSkipped) ? NodeStatus::Skipped : NodeStatus::Success;
}

NodeStatus Tree::tickFallback(std::uint32_t i, Node& n) {
  if (n.status != NodeStatus::Running) n.flags |= kAllSkipped;
  std::uint32_t c = n.cursor ? static_cast<std::uint32_t>(n.cursor) : i + 1;
  while (c < n.end) {
    const NodeStatus s = tickNode(c);
    if (s != NodeStatus::Skipped && s != NodeStatus::Running)
      n.flags &= static_cast<std::uint8_t>(~kAllSkipped);
    if (s == NodeStatus::Running) {
      n.cursor = static_cast<std::int32_t>(c);
      return s;
    }
    if (s == NodeStatus::Success) {
      resetChildren(i);
      n.cursor = 0;
      return s;
    }
    c = nodes_[c].end;
  }
  resetChildren(i);
  n.cursor = 0;
  return (n.flags & kAllSkipped) ? NodeStatus::Skipped : NodeStatus::Failure;
}

NodeStatus Tree::tickReactive(std::uint32_t i, Node& n, NodeStatus keep_going) {
  bool all_skipped = true;
  for (std::uint32_t c = i + 1; c < n.end; c = nodes_[c].end) {
    const NodeStatus s = tickNode(c);
    all_skipped &= s == NodeStatus::Skipped;
    if (s == NodeStatus::Running) {
      // Only one child may be active: whatever ran before (a later child that an earlier one
      // now pre-empts, or an earlier one that finished) goes back to IDLE.
      for (std::uint32_t d = i + 1; d < n.end; d = nodes_[d].end) {
        if (d != c) resetNode(d);
      }
      return s;
    }
    if (s == NodeStatus::Skipped) {
      resetNode(c);
      continue;
    }
    if (s != keep_going) {
      resetChildren(i);
      return s;
    }
  }
  resetChildren(i);
  return all_skipped ? NodeStatus::Skipped : keep_going;
}

NodeStatus Tree::tickParallel(std::uint32_t i, Node& n) {
  const std::int64_t children = n.wide;
  std::int64_t skipped = 0;
  for (std::uint32_t c = i + 1; c < n.end; c = nodes_[c].end) {
    if (!isCompleted(nodes_[c].status)) {
      switch (tickNode(c)) {
        case NodeStatus::Skipped:
          ++skipped;
          break;
        case NodeStatus::Success:
          ++n.cursor;
          break;
        case NodeStatus::Failure:
          ++n.counter;
          break;
        default:
          break;
      }
    }
    const bool succeeded = n.cursor >= n.a || (n.option && n.cursor + skipped >= n.a);
    const bool failed = children - n.counter < n.a || n.counter == n.b;
    if (succeeded || failed) {
      n.cursor = 0;
      n.counter = 0;
      resetChildren(i);
      return succeeded ? NodeStatus::Success : NodeStatus::Failure;
    }
  }
  return skipped == children ? NodeStatus::Skipped : NodeStatus::Running;
}

NodeStatus Tree::tickParallelAll(std::uint32_t i, Node& n) {
  const std::int64_t children = n.wide;
  std::int64_t skipped = 0;
  std::int64_t completed = 0;
  for (std::uint32_t c = i + 1; c < n.end; c = nodes_[c].end) {
    if (isCompleted(nodes_[c].status)) {
      ++completed;
      continue;
    }
    switch (tickNode(c)) {
      case NodeStatus::Skipped:
        ++skipped;
        break;
      case NodeStatus::Success:
        ++completed;
        break;
      case NodeStatus::Failure:
        ++completed;
        ++n.counter;
        break;
      default:
        break;
    }
  }
  if (skipped == children) return NodeStatus::Skipped;
  if (skipped + completed < children) return NodeStatus::Running;
  const NodeStatus result = n.counter >= n.a ? NodeStatus::Failure : NodeStatus::Success;
  n.counter = 0;
  resetChildren(i);
  return result;
}

NodeStatus Tree::tickIfThenElse(std::uint32_t i, Node& n) {
  const std::uint32_t condition = i + 1;
  if (n.cursor == 0) {
    const NodeStatus s = tickNode(condition);
    if (s == NodeStatus::Running) return s;
    const std::uint32_t then_branch = nodes_[condition].end;
    const std::uint32_t else_branch = nodes_[then_branch].end;
    if (s == NodeStatus::Success) {
      n.cursor = static_cast<std::int32_t>(then_branch);
    } else if (s == NodeStatus::Failure && else_branch < n.end) {
      n.cursor = static_cast<std::int32_t>(else_branch);
    } else {
      resetChildren(i);
      return s;
    }
  }
  const NodeStatus s = tickNode(static_cast<std::uint32_t>(n.cursor));
  if (s == NodeStatus::Running) return s;
  resetChildren(i);
  n.cursor = 0;
  return s;
}

NodeStatus Tree::tickWhileDoElse(std::uint32_t i, Node& n) {
  const std::uint32_t condition = i + 1;
  const std::uint32_t do_branch = nodes_[condition].end;
  const std::uint32_t else_branch = nodes_[do_branch].end;
  const bool has_else = else_branch < n.end;
  NodeStatus s = tickNode(condition);
  if (s == NodeStatus::Running) return s;
  if (s == NodeStatus::Success) {
    if (has_else) resetNode(else_branch);
    s = tickNode(do_branch);
  } else if (s == NodeStatus::Failure && has_else) {
    resetNode(do_branch);
    s = tickNode(else_branch);
  }
  if (s == NodeStatus::Running) return s;
  resetChildren(i);
  return s;
}

NodeStatus Tree::tickRecovery(std::uint32_t i, Node& n) {
  const std::uint32_t first = i + 1;
  const std::uint32_t second = nodes_[first].end;
  auto finish = [&](NodeStatus s) {
    resetChildren(i);
    n.cursor = 0;
    n.counter = 0;
    return s;
  };
  while (n.counter <= n.a) {
    if (n.cursor == 0) {
      const NodeStatus s = tickNode(first);
      if (s == NodeStatus::Running) return s;
      if (s != NodeStatus::Failure) return finish(s);  // SUCCESS or SKIPPED
      if (n.counter >= n.a) return finish(NodeStatus::Failure);
      resetNode(first);
      n.cursor = 1;
    } else {
      const NodeStatus s = tickNode(second);
      if (s == NodeStatus::Running) return s;
      if (s == NodeStatus::Skipped) {
        // No recovery is possible; this does not count as a retry.
        resetNode(second);
        n.cursor = 0;
        return NodeStatus::Failure;
      }
      if (s == NodeStatus::Failure) return finish(s);
      resetNode(second);
      ++n.counter;
      n.cursor = 0;
    }
  }
  return finish(NodeStatus::Failure);
}

NodeStatus Tree::tickPipeline(std::uint32_t i, Node& n) {
  const std::uint32_t last = n.cursor ? static_cast<std::uint32_t>(n.cursor) : i + 1;
  for (std::uint32_t c = i + 1; c < n.end; c = nodes_[c].end) {
    const NodeStatus s = tickNode(c);
    if (s == NodeStatus::Failure) {
      resetChildren(i);
      n.cursor = 0;
      return s;
    }
    if (s == NodeStatus::Running && c >= last) {
      n.cursor = static_cast<std::int32_t>(c);
      return s;
    }
  }
  resetChildren(i);
  n.cursor = 0;
  return NodeStatus::Success;
}

NodeStatus Tree::tickRoundRobin(std::uint32_t i, Node& n) {
  const std::uint32_t first = i + 1;
  std::uint32_t c = n.cursor ? static_cast<std::uint32_t>(n.cursor) : first;
  auto next = [&](std::uint32_t from) {
    const std::uint32_t to = nodes_[from].end;
    return to >= n.end ? first : to;
  };
  while (n.counter < n.wide) {
    const NodeStatus s = tickNode(c);
    if (s == NodeStatus::Running) {
      n.cursor = static_cast<std::int32_t>(c);
      return s;
    }
    c = next(c);
    if (s == NodeStatus::Success) {
      n.cursor = static_cast<std::int32_t>(c);
      n.counter = 0;
      resetChildren(i);
      return s;
    }
    ++n.counter;
  }
  resetChildren(i);
  n.cursor = 0;
  n.counter = 0;
  return NodeStatus::Failure;
}

NodeStatus Tree::tickRepeat(std::uint32_t i, Node& n) {
  const bool forever = n.a < 0;
  while (forever || n.counter < n.a) {
    const NodeStatus s = tickNode(i + 1);
    if (s == NodeStatus::Running) return s;
    resetNode(i + 1);
    if (s == NodeStatus::Failure) {
      n.counter = 0;
      return s;
    }
    if (s == NodeStatus::Skipped) return s;
    // An unbounded loop yields after each cycle, so a synchronous child cannot hang the tick.
    if (forever) return NodeStatus::Running;
    ++n.counter;
  }
  n.counter = 0;
  return NodeStatus::Success;
}

NodeStatus Tree::tickRetry(std::uint32_t i, Node& n) {
  const bool forever = n.a < 0;
  if (n.status != NodeStatus::Running) n.flags |= kAllSkipped;
  while (forever || n.counter < n.a) {
    const NodeStatus s = tickNode(i + 1);
    if (s != NodeStatus::Skipped && s != NodeStatus::Running)
      n.flags &= static_cast<std::uint8_t>(~kAllSkipped);
    if (s == NodeStatus::Running) return s;
    resetNode(i + 1);
    if (s == NodeStatus::Success) {
      n.counter = 0;
      return s;
    }
    if (s == NodeStatus::Skipped) return s;
    if (forever) return NodeStatus::Running;
    ++n.counter;
  }
  n.counter = 0;
  return (n.flags & kAllSkipped) ? NodeStatus::Skipped : NodeStatus::Failure;
}

NodeStatus Tree::tickTimeout(std::uint32_t i, Node& n) {
  const bool limited = n.wide > 0;
  if (!(n.flags & kArmed)) {
    n.time = now() + n.wide;
    n.flags |= kArmed;
  }
  if (limited && now() >= n.time) {
    resetNode(i + 1);
    n.flags &= static_cast<std::uint8_t>(~kArmed);
    return NodeStatus::Failure;
  }
  const NodeStatus s = tickNode(i + 1);
  if (s == NodeStatus::Running) {
    if (limited) noteDeadline(n.time);
    return s;
  }
  n.flags &= static_cast<std::uint8_t>(~kArmed);
  resetNode(i + 1);
  return s;
}

NodeStatus Tree::tickDelay(std::uint32_t i, Node& n) {
  if (!(n.flags & kArmed)) {
    n.time = now() + n.wide;
    n.flags |= kArmed;
  }
  if (now() < n.time) {
    noteDeadline(n.time);
    return NodeStatus::Running;
  }
  const NodeStatus s = tickNode(i + 1);
  if (s != NodeStatus::Running) {
    n.flags &= static_cast<std::uint8_t>(~kArmed);
    resetNode(i + 1);
  }
  return s;
}

NodeStatus Tree::tickRunOnce(std::uint32_t i, Node& n) {
  if (n.flags & kDone) return n.option ? NodeStatus::Skipped : static_cast<NodeStatus>(n.b);
  const NodeStatus s = tickNode(i + 1);
  if (isCompleted(s)) {
    n.flags |= kDone;
    n.b = static_cast<std::int32_t>(s);
    resetNode(i + 1);
  }
  return s;
}

NodeStatus Tree::tickRateController(std::uint32_t i, Node& n) {
  if (n.status == NodeStatus::Idle) {
    n.time = now();
    n.flags |= kFirst;
  }
  const bool due =
      (n.flags & kFirst) || nodes_[i + 1].status == NodeStatus::Running || now() - n.time >= n.wide;
  if (!due) {
    noteDeadline(n.time + n.wide);
    return NodeStatus::Running;
  }
  n.flags &= static_cast<std::uint8_t>(~kFirst);
  const NodeStatus s = tickNode(i + 1);
  if (s == NodeStatus::Success) n.time = now();
  if (isCompleted(s)) resetNode(i + 1);
  return s;
}

NodeStatus Tree::tickSleep(Node& n) {
  if (n.status == NodeStatus::Success) return n.status;  // a stateful action in BT.CPP: kept
  if (n.status != NodeStatus::Running) {
    if (n.wide <= 0) return NodeStatus::Success;
    n.time = now() + n.wide;
  }
  if (now() >= n.time) return NodeStatus::Success;
  noteDeadline(n.time);
  return NodeStatus::Running;
}

NodeStatus Tree::tickExpression(std::uint32_t i, Node& n, bool condition) {
  const EvalError error = evaluate(n);
  if (error != EvalError::None) [[unlikely]] {
    if (!(n.flags & kReported)) {
      constexpr std::string_view kProblems[] = {"", "division by zero", "modulo by zero",
                                                "index out of range", "integer overflow"};
      const std::string_view problem = kProblems[static_cast<int>(error)];
      std::string_view source;
      for (const SourceRef& ref : sources_) {
        if (ref.code_start == n.a)
          source = std::string_view(source_text_).substr(ref.offset, ref.size);
      }
      reportOnce(i, source.empty() ? fmt::format("expression failed: {}", problem)
                                   : fmt::format("expression `{}` failed: {}", source, problem));
    }
    return NodeStatus::Failure;
  }
  if (!condition) return NodeStatus::Success;
  return stack_[0].b ? NodeStatus::Success : NodeStatus::Failure;
}

NodeStatus Tree::tickUser(std::uint32_t i, Node& n) {
  // BT.CPP's StatefulActionNode::tick: once finished, a stateful action returns its result again
  // without onStart() until its parent resets it (PipelineSequence re-ticks its earlier
  // children, WhileDoElse its condition; docs/semantics.md, "Leaves").
  // Tested after IDLE, so a leaf that starts (a sync action in a sequence) pays nothing more.
  if (n.status != NodeStatus::Idle && n.status != NodeStatus::Running && n.option &&
      n.status != NodeStatus::Skipped) [[unlikely]]
    return n.status;
  UserNode& u = *users_[static_cast<std::size_t>(n.a)];
  NodeStatus s = NodeStatus::Failure;
  // A user node that throws fails, reported once, like one that returns IDLE: the agent keeps
  // running (docs/semantics.md, "Runtime failures are FAILURE"). Free unless something throws.
  try {
    s = n.status == NodeStatus::Running ? u.onRunning() : u.onStart();
  } catch (const std::exception& e) {
    reportOnce(i, fmt::format("the node threw: {}; treated as FAILURE", e.what()));
    return NodeStatus::Failure;
  }
  if (s == NodeStatus::Idle) [[unlikely]] {
    reportOnce(i, "the node returned IDLE, which is not a tick result; treated as FAILURE");
    return NodeStatus::Failure;
  }
  return s;
}

void Tree::sendGoal(Node& n) {
  ClientState& cs = *clients_[static_cast<std::size_t>(n.a)];
  GoalMessage goal{(*goal_ids_)++, GoalMessageKind::Goal, {}};
  goal.command.reserve(cs.command_slots.size());
  for (std::int32_t slot : cs.command_slots) goal.command.push_back(blackboard_->value(slot));
  n.time = static_cast<std::int64_t>(goal.goal_id);
  n.cursor = 0;
  if (log_) [[unlikely]]  // before the send: the goal's receipt may be logged before it returns
    log_->message(now(), MessageEvent::SentCommand,
                  static_cast<std::uint8_t>(GoalMessageKind::Goal), cs.name, goal.goal_id,
                  static_cast<std::uint32_t>(&n - nodes_.data()) + log_offset_, log_instance_);
  cs.endpoint->send(std::move(goal));
}

NodeStatus Tree::tickActionClient(std::uint32_t i, Node& n) {
  ClientState& cs = *clients_[static_cast<std::size_t>(n.a)];
  if (n.status != NodeStatus::Running) sendGoal(n);
  while (cs.endpoint->poll(cs.reply)) {
    if (cs.reply.goal_id != static_cast<std::uint64_t>(n.time)) continue;  // a stale goal
    if (log_) [[unlikely]]
      log_->message(now(), MessageEvent::ReceivedReply, static_cast<std::uint8_t>(cs.reply.kind),
                    cs.name, cs.reply.goal_id, i + log_offset_, log_instance_);
    switch (cs.reply.kind) {
      case ReplyKind::Accepted:
      case ReplyKind::Running:
        n.cursor = 1;
        break;
      case ReplyKind::Rejected:
      case ReplyKind::Canceled:
        return NodeStatus::Failure;
      case ReplyKind::ServerLost:
        reportOnce(i, fmt::format("channel '{}': the server stopped responding", cs.name));
        return NodeStatus::Failure;
      case ReplyKind::Skipped:
      case ReplyKind::Succeeded:
      case ReplyKind::Failed: {
        if (cs.reply.state.size() != cs.state_slots.size()) {
          reportOnce(i, fmt::format("channel '{}': reply carries {} state values, expected {}",
                                    cs.name, cs.reply.state.size(), cs.state_slots.size()));
          return NodeStatus::Failure;
        }
        try {
          for (std::size_t k = 0; k < cs.state_slots.size(); ++k) {
            blackboard_->assign(cs.state_slots[k], cs.reply.state[k]);
          }
        } catch (const SpecError& e) {
          reportOnce(i, fmt::format("channel '{}': {}", cs.name, e.what()));
          return NodeStatus::Failure;
        }
        if (cs.reply.kind == ReplyKind::Skipped) return NodeStatus::Skipped;
        return cs.reply.kind == ReplyKind::Succeeded ? NodeStatus::Success : NodeStatus::Failure;
      }
    }
  }
  return NodeStatus::Running;
}

NodeStatus Tree::tickServerRoot(std::uint32_t i, Node& n) {
  ServerState& ss = *servers_[static_cast<std::size_t>(n.a)];
  const std::uint32_t child = i + 1;
  auto state_values = [&] {
    std::vector<Value> state;
    state.reserve(ss.state_slots.size());
    for (std::int32_t slot : ss.state_slots) state.push_back(blackboard_->value(slot));
    return state;
  };
  auto reply = [&](ReplyMessage message) {
    if (log_) [[unlikely]]  // before the send, as for a command
      log_->message(now(), MessageEvent::SentReply, static_cast<std::uint8_t>(message.kind),
                    ss.name, message.goal_id, i + log_offset_, log_instance_);
    ss.endpoint->send(std::move(message));
  };
  while (ss.endpoint->poll(ss.goal)) {
    const auto id = static_cast<std::int64_t>(ss.goal.goal_id);
    if (log_) [[unlikely]]
      log_->message(now(), MessageEvent::ReceivedCommand, static_cast<std::uint8_t>(ss.goal.kind),
                    ss.name, ss.goal.goal_id, i + log_offset_, log_instance_);
    if (ss.goal.kind == GoalMessageKind::Cancel) {
      if (n.cursor && id == n.time) {
        resetNode(child);
        n.cursor = 0;
        reply(ReplyMessage{ss.goal.goal_id, ReplyKind::Canceled, state_values()});
      }
      continue;
    }
    if (n.cursor) {  // a new goal pre-empts the current one
      resetNode(child);
      reply(ReplyMessage{static_cast<std::uint64_t>(n.time), ReplyKind::Canceled, state_values()});
      n.cursor = 0;
    }
    try {
      if (ss.goal.command.size() != ss.command_slots.size()) {
        throw SpecError(fmt::format("goal carries {} command values, expected {}",
                                    ss.goal.command.size(), ss.command_slots.size()));
      }
      for (std::size_t k = 0; k < ss.command_slots.size(); ++k) {
        blackboard_->assign(ss.command_slots[k], ss.goal.command[k]);
      }
    } catch (const SpecError& e) {
      reportOnce(i, fmt::format("channel '{}': {}", ss.name, e.what()));
      reply(ReplyMessage{ss.goal.goal_id, ReplyKind::Rejected, {}});
      continue;
    }
    n.cursor = 1;
    n.time = id;
    reply(ReplyMessage{ss.goal.goal_id, ReplyKind::Accepted, {}});
  }
  if (n.cursor) {
    const NodeStatus s = tickNode(child);
    if (s == NodeStatus::Running && n.cursor == 1) {  // reported once per goal, not per tick
      n.cursor = 2;
      reply(ReplyMessage{static_cast<std::uint64_t>(n.time), ReplyKind::Running, {}});
    } else if (s == NodeStatus::Skipped) {
      reply(ReplyMessage{static_cast<std::uint64_t>(n.time), ReplyKind::Skipped, state_values()});
      n.cursor = 0;
      resetNode(child);
      return NodeStatus::Success;  // the task did not fail: the robot's recovery does not run
    } else if (s != NodeStatus::Running) {
      reply(ReplyMessage{static_cast<std::uint64_t>(n.time),
                         s == NodeStatus::Success ? ReplyKind::Succeeded : ReplyKind::Failed,
                         state_values()});
      n.cursor = 0;
      resetNode(child);
      // The finished goal's status is the server's for this tick, so that a
      // robot's Fallback(task_server, recovery) runs its recovery when the task
      // fails (the paper's eq. 3). Waiting for a goal is RUNNING.
      return s == NodeStatus::Success ? NodeStatus::Success : NodeStatus::Failure;
    }
  }
  return NodeStatus::Running;
}

void Tree::reportOnce(std::uint32_t i, std::string message) {
  Node& n = nodes_[i];
  if (n.flags & kReported) return;
  n.flags |= kReported;
  RuntimeDiagnostic d{i, path(i), std::move(message)};
  if (on_diagnostic_) {
    on_diagnostic_(d);
  } else {
    fmt::print(stderr, "canopy: {}: {}: {}\n", host_, d.path, d.message);
  }
  diagnostics_.push_back(std::move(d));
}

// ---------------------------------------------------------------------------------------------
// The expression machine. Operands were type-checked at load; slot operands are arena offsets.

namespace {

template <class T>
T loadAt(const std::byte* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <class T>
void storeAt(std::byte* p, const T& v) {
  std::memcpy(p, &v, sizeof v);
}

template <class V>
void assignArray(std::byte* to, const std::byte* from) {
  // Copy assignment keeps the destination's buffer when it is large enough.
  *std::launder(reinterpret_cast<std::vector<V>*>(to)) =
      *std::launder(reinterpret_cast<const std::vector<V>*>(from));
}

/// Whole-array copy between two slots holding arrays of `element`.
void copyArray(BaseType element, std::byte* to, const std::byte* from) {
  switch (element) {
    case BaseType::Bool:
      return assignArray<bool>(to, from);
    case BaseType::Int:
      return assignArray<std::int64_t>(to, from);
    case BaseType::Float:
      return assignArray<double>(to, from);
    case BaseType::String:
      return assignArray<std::string>(to, from);
    case BaseType::Duration:
      return assignArray<Duration>(to, from);
    case BaseType::Pose2D:
      return assignArray<Pose2D>(to, from);
    case BaseType::Opaque:
      return;
  }
}

}  // namespace

// One case per row of instructions.def and no default: with -Wswitch an error here, an
// instruction added to the table without its case here fails the build, whatever the flags.
#pragma GCC diagnostic push
#pragma GCC diagnostic error "-Wswitch"
Tree::EvalError Tree::evaluate(const Node& n) {
  Cell* sp = stack_.data();
  const Instr* pc = code_.data() + n.a;
  const Instr* const end = pc + n.b;
  std::byte* const base = arena_;
  for (; pc < end; ++pc) {
    const Instr& in = *pc;
    switch (in.op) {
      case Op::PushBool:
        (sp++)->b = in.imm != 0;
        break;
      case Op::PushInt:
        (sp++)->i = in.imm;
        break;
      case Op::PushFloat:
        (sp++)->f = std::bit_cast<double>(in.imm);
        break;
      case Op::PushString:
        (sp++)->s = &strings_[static_cast<std::size_t>(in.arg)];
        break;
      case Op::LoadBool:
        (sp++)->b = loadAt<bool>(base + in.arg);
        break;
      case Op::LoadInt:
        (sp++)->i = loadAt<std::int64_t>(base + in.arg);
        break;
      case Op::LoadFloat:
        (sp++)->f = loadAt<double>(base + in.arg);
        break;
      case Op::LoadPose: {
        const Pose2D p = loadAt<Pose2D>(base + in.arg);
        sp[0].f = p.x;
        sp[1].f = p.y;
        sp[2].f = p.yaw;
        sp += 3;
        break;
      }
      case Op::LoadString:
        (sp++)->s = std::launder(reinterpret_cast<const std::string*>(base + in.arg));
        break;
      case Op::StoreBool:
        storeAt(base + in.arg, (--sp)->b);
        break;
      case Op::StoreInt:
        storeAt(base + in.arg, (--sp)->i);
        break;
      case Op::StoreFloat:
        storeAt(base + in.arg, (--sp)->f);
        break;
      case Op::StorePose: {
        sp -= 3;
        storeAt(base + in.arg, Pose2D{sp[0].f, sp[1].f, sp[2].f});
        break;
      }
      case Op::StoreString:
        *std::launder(reinterpret_cast<std::string*>(base + in.arg)) = *(--sp)->s;
        break;
      case Op::IndexBool:
      case Op::IndexInt:
      case Op::IndexFloat:
      case Op::IndexPose:
      case Op::IndexString: {
        const std::int64_t index = sp[-1].i;
        std::byte* const slot = base + in.arg;
        auto fetch = [&]<class V>(std::type_identity<V>) -> const V* {
          const auto& v = *std::launder(reinterpret_cast<const std::vector<V>*>(slot));
          if (index < 0 || static_cast<std::uint64_t>(index) >= v.size()) return nullptr;
          return v.data() + index;
        };
        switch (in.op) {
          case Op::IndexBool: {
            const auto& v = *std::launder(reinterpret_cast<const std::vector<bool>*>(slot));
            if (index < 0 || static_cast<std::uint64_t>(index) >= v.size()) {
              return EvalError::IndexOutOfRange;
            }
            sp[-1].b = v[static_cast<std::size_t>(index)];
            break;
          }
          case Op::IndexInt: {
            if (in.slot_base == BaseType::Duration) {
              const Duration* d = fetch(std::type_identity<Duration>{});
              if (!d) return EvalError::IndexOutOfRange;
              sp[-1].i = d->count();
            } else {
              const std::int64_t* v = fetch(std::type_identity<std::int64_t>{});
              if (!v) return EvalError::IndexOutOfRange;
              sp[-1].i = *v;
            }
            break;
          }
          case Op::IndexFloat: {
            const double* v = fetch(std::type_identity<double>{});
            if (!v) return EvalError::IndexOutOfRange;
            sp[-1].f = *v;
            break;
          }
          case Op::IndexPose: {
            const Pose2D* v = fetch(std::type_identity<Pose2D>{});
            if (!v) return EvalError::IndexOutOfRange;
            sp[-1].f = v->x;
            sp[0].f = v->y;
            sp[1].f = v->yaw;
            sp += 2;
            break;
          }
          default: {
            const std::string* v = fetch(std::type_identity<std::string>{});
            if (!v) return EvalError::IndexOutOfRange;
            sp[-1].s = v;
            break;
          }
        }
        break;
      }
      case Op::StoreIndexBool:
      case Op::StoreIndexInt:
      case Op::StoreIndexFloat:
      case Op::StoreIndexPose:
      case Op::StoreIndexString: {
        const int value_cells = in.op == Op::StoreIndexPose ? 3 : 1;
        Cell* value = sp - value_cells;
        const std::int64_t index = value[-1].i;
        sp = value - 1;
        std::byte* const slot = base + in.arg;
        auto place = [&]<class V>(std::type_identity<V>) -> V* {
          auto& v = *std::launder(reinterpret_cast<std::vector<V>*>(slot));
          if (index < 0 || static_cast<std::uint64_t>(index) >= v.size()) return nullptr;
          return v.data() + index;
        };
        switch (in.op) {
          case Op::StoreIndexBool: {
            auto& v = *std::launder(reinterpret_cast<std::vector<bool>*>(slot));
            if (index < 0 || static_cast<std::uint64_t>(index) >= v.size()) {
              return EvalError::IndexOutOfRange;
            }
            v[static_cast<std::size_t>(index)] = value->b;
            break;
          }
          case Op::StoreIndexInt: {
            if (in.slot_base == BaseType::Duration) {
              Duration* d = place(std::type_identity<Duration>{});
              if (!d) return EvalError::IndexOutOfRange;
              *d = Duration{value->i};
            } else {
              std::int64_t* v = place(std::type_identity<std::int64_t>{});
              if (!v) return EvalError::IndexOutOfRange;
              *v = value->i;
            }
            break;
          }
          case Op::StoreIndexFloat: {
            double* v = place(std::type_identity<double>{});
            if (!v) return EvalError::IndexOutOfRange;
            *v = value->f;
            break;
          }
          case Op::StoreIndexPose: {
            Pose2D* v = place(std::type_identity<Pose2D>{});
            if (!v) return EvalError::IndexOutOfRange;
            *v = Pose2D{value[0].f, value[1].f, value[2].f};
            break;
          }
          default: {
            std::string* v = place(std::type_identity<std::string>{});
            if (!v) return EvalError::IndexOutOfRange;
            *v = *value->s;
            break;
          }
        }
        break;
      }
      case Op::LenArray: {
        std::byte* const slot = base + in.arg;
        std::int64_t length = 0;
        switch (in.slot_base) {
          case BaseType::Bool:
            length = static_cast<std::int64_t>(
                std::launder(reinterpret_cast<const std::vector<bool>*>(slot))->size());
            break;
          case BaseType::Int:
            length = static_cast<std::int64_t>(
                std::launder(reinterpret_cast<const std::vector<std::int64_t>*>(slot))->size());
            break;
          case BaseType::Float:
            length = static_cast<std::int64_t>(
                std::launder(reinterpret_cast<const std::vector<double>*>(slot))->size());
            break;
          case BaseType::String:
            length = static_cast<std::int64_t>(
                std::launder(reinterpret_cast<const std::vector<std::string>*>(slot))->size());
            break;
          case BaseType::Duration:
            length = static_cast<std::int64_t>(
                std::launder(reinterpret_cast<const std::vector<Duration>*>(slot))->size());
            break;
          case BaseType::Pose2D:
            length = static_cast<std::int64_t>(
                std::launder(reinterpret_cast<const std::vector<Pose2D>*>(slot))->size());
            break;
          case BaseType::Opaque:
            break;
        }
        (sp++)->i = length;
        break;
      }
      case Op::LenString:
        sp[-1].i = static_cast<std::int64_t>(sp[-1].s->size());
        break;
      case Op::Field: {
        sp -= 3;
        sp[0].f = sp[in.arg].f;
        ++sp;
        break;
      }
      case Op::MakePose:
        break;
      case Op::IntToFloat:
        sp[-1].f = static_cast<double>(sp[-1].i);
        break;
      case Op::FloatToInt: {
        const double v = sp[-1].f;
        if (!(v > -9.2233720368547758e18 && v < 9.2233720368547758e18)) return EvalError::Overflow;
        sp[-1].i = static_cast<std::int64_t>(v);
        break;
      }
      case Op::AddI:
        --sp;
        if (__builtin_add_overflow(sp[-1].i, sp[0].i, &sp[-1].i)) return EvalError::Overflow;
        break;
      case Op::SubI:
        --sp;
        if (__builtin_sub_overflow(sp[-1].i, sp[0].i, &sp[-1].i)) return EvalError::Overflow;
        break;
      case Op::MulI:
        --sp;
        if (__builtin_mul_overflow(sp[-1].i, sp[0].i, &sp[-1].i)) return EvalError::Overflow;
        break;
      case Op::DivI:
        --sp;
        if (sp[0].i == 0) return EvalError::DivisionByZero;
        if (sp[0].i == -1 && sp[-1].i == std::numeric_limits<std::int64_t>::min()) {
          return EvalError::Overflow;
        }
        sp[-1].i /= sp[0].i;
        break;
      case Op::ModI:
        --sp;
        if (sp[0].i == 0) return EvalError::ModuloByZero;
        sp[-1].i = sp[0].i == -1 ? 0 : sp[-1].i % sp[0].i;
        break;
      case Op::NegI:
        if (sp[-1].i == std::numeric_limits<std::int64_t>::min()) return EvalError::Overflow;
        sp[-1].i = -sp[-1].i;
        break;
      case Op::AbsI:
        if (sp[-1].i == std::numeric_limits<std::int64_t>::min()) return EvalError::Overflow;
        sp[-1].i = sp[-1].i < 0 ? -sp[-1].i : sp[-1].i;
        break;
      case Op::MinI:
        --sp;
        sp[-1].i = std::min(sp[-1].i, sp[0].i);
        break;
      case Op::MaxI:
        --sp;
        sp[-1].i = std::max(sp[-1].i, sp[0].i);
        break;
      case Op::AddF:
        --sp;
        sp[-1].f += sp[0].f;
        break;
      case Op::SubF:
        --sp;
        sp[-1].f -= sp[0].f;
        break;
      case Op::MulF:
        --sp;
        sp[-1].f *= sp[0].f;
        break;
      case Op::DivF:
        --sp;
        if (sp[0].f == 0.0) return EvalError::DivisionByZero;
        sp[-1].f /= sp[0].f;
        break;
      case Op::ModF:
        --sp;
        if (sp[0].f == 0.0) return EvalError::ModuloByZero;
        sp[-1].f = std::fmod(sp[-1].f, sp[0].f);
        break;
      case Op::NegF:
        sp[-1].f = -sp[-1].f;
        break;
      case Op::AbsF:
        sp[-1].f = std::fabs(sp[-1].f);
        break;
      case Op::MinF:
        --sp;
        sp[-1].f = std::fmin(sp[-1].f, sp[0].f);
        break;
      case Op::MaxF:
        --sp;
        sp[-1].f = std::fmax(sp[-1].f, sp[0].f);
        break;
      case Op::EqI:
        --sp;
        sp[-1].b = sp[-1].i == sp[0].i;
        break;
      case Op::NeI:
        --sp;
        sp[-1].b = sp[-1].i != sp[0].i;
        break;
      case Op::LtI:
        --sp;
        sp[-1].b = sp[-1].i < sp[0].i;
        break;
      case Op::LeI:
        --sp;
        sp[-1].b = sp[-1].i <= sp[0].i;
        break;
      case Op::GtI:
        --sp;
        sp[-1].b = sp[-1].i > sp[0].i;
        break;
      case Op::GeI:
        --sp;
        sp[-1].b = sp[-1].i >= sp[0].i;
        break;
      case Op::EqF:
        --sp;
        sp[-1].b = sp[-1].f == sp[0].f;
        break;
      case Op::NeF:
        --sp;
        sp[-1].b = sp[-1].f != sp[0].f;
        break;
      case Op::LtF:
        --sp;
        sp[-1].b = sp[-1].f < sp[0].f;
        break;
      case Op::LeF:
        --sp;
        sp[-1].b = sp[-1].f <= sp[0].f;
        break;
      case Op::GtF:
        --sp;
        sp[-1].b = sp[-1].f > sp[0].f;
        break;
      case Op::GeF:
        --sp;
        sp[-1].b = sp[-1].f >= sp[0].f;
        break;
      case Op::EqB:
        --sp;
        sp[-1].b = sp[-1].b == sp[0].b;
        break;
      case Op::NeB:
        --sp;
        sp[-1].b = sp[-1].b != sp[0].b;
        break;
      case Op::EqS:
        --sp;
        sp[-1].b = *sp[-1].s == *sp[0].s;
        break;
      case Op::NeS:
        --sp;
        sp[-1].b = *sp[-1].s != *sp[0].s;
        break;
      case Op::Not:
        sp[-1].b = !sp[-1].b;
        break;
      case Op::Jump:
        pc += in.arg - 1;
        break;
      case Op::JumpIfFalse:
        if (!(--sp)->b) pc += in.arg - 1;
        break;
      case Op::AndJump:
        if (!sp[-1].b) {
          pc += in.arg - 1;
        } else {
          --sp;
        }
        break;
      case Op::OrJump:
        if (sp[-1].b) {
          pc += in.arg - 1;
        } else {
          --sp;
        }
        break;
      case Op::Pop:
        sp -= in.arg;
        break;
      case Op::CopyArray:
        copyArray(in.slot_base, base + in.arg, base + in.imm);
        break;
    }
  }
  return EvalError::None;
}
#pragma GCC diagnostic pop

}  // namespace canopy::engine
