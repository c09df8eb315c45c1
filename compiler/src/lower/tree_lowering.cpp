#include "canopy/compiler/lower/tree_lowering.h"

#include <fmt/format.h>

#include <algorithm>
#include <optional>

#include "canopy/compiler/sema/sema.h"

namespace canopy::lower {

using format::NodeKind;
using split::Node;

namespace {

[[noreturn]] void unsupported(SourceRange at, const std::string& what) {
  throw LoweringError(at, "unsupported in this version: " + what);
}
[[noreturn]] void internal(SourceRange at, const std::string& what) {
  throw LoweringError(at, "internal error: " + what);
}

bool scalar(const Type& t) {
  return !t.isArray() && t.kind != TypeKind::Opaque;
}

const split::PortBinding* findArg(const Node& n, const char* port) {
  for (const split::PortBinding& a : n.args) {
    if (a.port == port && a.value) return &a;
  }
  // A control node's one argument may be written positionally: `timeout(2min)`, `retry(3)`.
  if (n.args.size() == 1 && n.args[0].port.empty() && n.args[0].value) return &n.args[0];
  return nullptr;
}

}  // namespace

TreeLowering::TreeLowering(const split::SplitProgram& program, split::HostId host,
                           SourceName source_name)
    : program_(program),
      host_(host),
      expressions_(spec_.blackboard, *this),
      source_name_(std::move(source_name)) {}

format::TreeSpec TreeLowering::run() {
  const split::Host& h = program_.hosts.at(host_);
  spec_.host = h.name;
  if (h.tick_nanoseconds > 0) spec_.tick_period = format::Duration{h.tick_nanoseconds};
  const split::NodePtr& root = program_.trees.at(host_).root;
  if (!root) internal({}, fmt::format("host `{}` has no tree to lower", h.name));
  std::set<std::string> siblings;
  lower(*root, siblings);
  // A tree with no positions at all (every statement synthesised) carries none.
  const bool positioned = std::any_of(spec_.origins.begin(), spec_.origins.end(),
                                      [](const format::NodeOrigin& o) { return o.line != 0; });
  if (!positioned) {
    spec_.origins.clear();
    spec_.sources.clear();
  }
  try {
    format::validateTree(spec_);
  } catch (const format::SpecError& e) {
    internal(root->range,
             fmt::format("the tree lowered for `{}` is invalid: {}", h.name, e.what()));
  }
  return std::move(spec_);
}

// ------------------------------------------------------------------ names and slots

std::int32_t TreeLowering::addSlot(const std::string& name, const Type& type, SourceRange at,
                                   format::Value initial) {
  if (auto it = slots_.find(name); it != slots_.end()) return it->second;
  format::SlotSpec s;
  s.name = name;
  s.type = runtimeType(type, at);
  if (type.kind == TypeKind::Opaque)
    s.opaque_type = type.name;
  else if (!initial.empty())
    s.initial = convertValue(std::move(initial), type);
  const auto index = static_cast<std::int32_t>(spec_.blackboard.slots.size());
  spec_.blackboard.slots.push_back(std::move(s));
  slots_.emplace(name, index);
  return index;
}

NameBinding TreeLowering::resolve(const ast::NameExpr& name, std::uint32_t instance) {
  const Symbol* sym = name.symbol;
  if (!sym) internal(name.range, fmt::format("`{}` was not resolved", name.name));
  switch (sym->kind) {
    case SymbolKind::Const: {
      if (auto it = vars_.find({0, sym}); it != vars_.end()) {
        return {it->second, spec_.blackboard.slots[static_cast<std::size_t>(it->second)].initial};
      }
      std::optional<format::Value> v =
          sym->var && sym->var->init ? expressions_.fold(*sym->var->init, 0) : std::nullopt;
      if (!v)
        unsupported(name.range,
                    fmt::format("constant `{}` is not a compile-time value", sym->name));
      return {-1, convertValue(std::move(*v), sym->type)};
    }
    case SymbolKind::GlobalVar:
    case SymbolKind::LocalVar: {
      const std::uint32_t owner = sym->kind == SymbolKind::GlobalVar ? 0 : instance;
      checkInstanceLocal(name, owner);
      if (auto it = vars_.find({owner, sym}); it != vars_.end()) return {it->second, {}};
      // An opaque planner variable used on one robot only lives on that robot (E0402).
      if (sym->kind == SymbolKind::GlobalVar && host_ != split::kPlannerHost &&
          sym->type.kind != TypeKind::Opaque) {
        internal(name.range, fmt::format("planner variable `{}` is read on host `{}` outside a "
                                         "channel",
                                         sym->name, program_.hosts[host_].name));
      }
      // Globals and the locals of `main` (which no Subtree node enters) start with their
      // initialiser as the slot's initial value.
      format::Value initial;
      if (sym->var && sym->var->init) {
        std::optional<format::Value> v = expressions_.fold(*sym->var->init, owner);
        if (!v)
          unsupported(sym->var->init->range,
                      "a non-constant initialiser of a variable of `main` or the planner");
        initial = std::move(*v);
      }
      std::string slot_name = sym->name;
      if (owner != 0) {
        auto inst = instance_names_.find(owner);
        slot_name =
            (inst != instance_names_.end() ? inst->second : std::string("main")) + "." + sym->name;
      }
      const std::int32_t slot = addSlot(slot_name, sym->type, name.range, std::move(initial));
      vars_[{owner, sym}] = slot;
      return {slot, {}};
    }
    case SymbolKind::Param: {
      const ParamKey key{instance, sym->name};
      if (auto it = param_slots_.find(key); it != param_slots_.end()) {
        checkInstanceLocal(name, instance);
        return {it->second, {}};
      }
      if (auto it = param_values_.find(key); it != param_values_.end()) {
        std::optional<format::Value> v = expressions_.fold(*it->second.expr, it->second.instance);
        return {-1, convertValue(std::move(*v), sym->type)};
      }
      if (sym->port && sym->port->default_value) {
        if (std::optional<format::Value> v = expressions_.fold(*sym->port->default_value, 0)) {
          return {-1, convertValue(std::move(*v), sym->type)};
        }
      }
      internal(name.range, fmt::format("parameter `{}` is not bound", sym->name));
    }
    default:
      internal(name.range, fmt::format("`{}` ({}) is not a value", sym->name, describe(sym->kind)));
  }
}

void TreeLowering::checkInstanceLocal(const ast::NameExpr& name, std::uint32_t owner) const {
  if (for_each_depth_ == 0 || body_instances_.count(owner)) return;
  unsupported(name.range,
              fmt::format("`{}` is declared outside the `for each` body that uses it (each robot's "
                          "instance has a blackboard of its own; declare it inside a tree the "
                          "body calls, or pass a constant)",
                          name.name));
}

std::int32_t TreeLowering::slotOf(const ast::NameExpr& name, std::uint32_t instance) {
  NameBinding b = resolve(name, instance);
  if (b.slot >= 0) return b.slot;
  // An array constant: a slot whose initial value it is, shared by every reader on the host.
  const Symbol* sym = name.symbol;
  std::string slot_name = sym->name;
  if (sym->kind == SymbolKind::Param) slot_name = instance_names_[instance] + "." + sym->name;
  const std::int32_t slot = addSlot(slot_name, sym->type, name.range, std::move(*b.constant));
  if (sym->kind == SymbolKind::Const)
    vars_[{0, sym}] = slot;
  else
    param_slots_[{instance, sym->name}] = slot;
  return slot;
}

std::int32_t TreeLowering::directSlot(const ast::Expr& e, const Type& type,
                                      std::uint32_t instance) {
  if (e.kind != ast::ExprKind::Name) return -1;
  const NameBinding b = resolve(e.as<ast::NameExpr>(), instance);
  if (b.slot < 0) return -1;
  const format::SlotSpec& s = spec_.blackboard.slots[static_cast<std::size_t>(b.slot)];
  if (s.type != runtimeType(type, e.range)) return -1;
  return b.slot;
}

std::string TreeLowering::channelSlotName(int channel, const std::string& field) const {
  return fmt::format("a{}.{}", program_.channels.at(static_cast<std::size_t>(channel)).index,
                     field);
}

std::int64_t TreeLowering::countArg(const Node& n, const char* port, std::int64_t fallback) {
  const split::PortBinding* a = findArg(n, port);
  if (!a) return fallback;
  std::optional<format::Value> v = expressions_.fold(*a->value, n.instance);
  const auto* i = v ? v->get<std::int64_t>() : nullptr;
  if (!i)
    unsupported(a->value->range, fmt::format("a `{}` that is not a compile-time constant", port));
  return *i;
}

format::Duration TreeLowering::durationArg(const Node& n, const char* port) {
  const split::PortBinding* a = findArg(n, port);
  std::optional<format::Value> v = a ? expressions_.fold(*a->value, n.instance) : std::nullopt;
  const auto* d = v ? v->get<format::Duration>() : nullptr;
  if (!d)
    unsupported(a ? a->value->range : n.range,
                fmt::format("a `{}` that is not a compile-time constant", port));
  return *d;
}

// ------------------------------------------------------------------ nodes

std::uint32_t TreeLowering::open(NodeKind kind, std::string base, std::set<std::string>& siblings,
                                 const std::string& doc) {
  for (char& c : base) {
    if (c == '/' || c == ' ' || c == '\t' || c == '\n') c = '_';
  }
  std::string name = base;
  for (int k = 2; siblings.count(name); ++k) name = fmt::format("{}_{}", base, k);
  siblings.insert(name);
  format::NodeSpec n;
  n.kind = kind;
  n.name = std::move(name);
  if (!doc.empty()) n.mutableDetails().doc = doc;
  const auto index = static_cast<std::uint32_t>(spec_.nodes.size());
  spec_.nodes.push_back(std::move(n));
  format::NodeOrigin& origin = spec_.origins.emplace_back();
  if (at_.valid()) {
    const auto [it, added] =
        source_index_.try_emplace(at_.file, static_cast<std::uint32_t>(spec_.sources.size()));
    if (added) spec_.sources.push_back(source_name_(at_.file));
    origin = {it->second, at_.begin.line, at_.begin.column};
  }
  return index;
}

void TreeLowering::lowerChildren(const Node& n) {
  std::set<std::string> siblings;
  for (const split::NodePtr& c : n.children) lower(*c, siblings);
}

void TreeLowering::leafScript(NodeKind kind, std::string base, format::Expression e,
                              std::set<std::string>& siblings, const std::string& doc) {
  const std::uint32_t i = open(kind, std::move(base), siblings, doc);
  spec_.nodes[i].expression = static_cast<std::int32_t>(spec_.expressions.size());
  spec_.expressions.push_back(std::move(e));
  close(i);
}

// A call's arguments (or a tree instance's copied parameters and locals) are computed by a
// Script when the call starts. `IfThenElse(Script, call)` runs that Script once per start and
// then returns the call's own status, SKIPPED included, resumes the call while it is RUNNING
// without computing the arguments again, and halts it with itself. A Sequence would turn the
// call's SKIPPED into SUCCESS (its first child succeeded), which the same call split, with its
// arguments in the command, does not (docs/semantics.md, "Split equivalence").
std::uint32_t TreeLowering::openBinding(std::string base, const char* script,
                                        format::Expression binding, std::set<std::string>& siblings,
                                        std::set<std::string>& inner, const std::string& doc) {
  const std::uint32_t i = open(NodeKind::IfThenElse, std::move(base), siblings, doc);
  leafScript(NodeKind::Script, script, std::move(binding), inner, {});
  return i;
}

void TreeLowering::lower(const Node& n, std::set<std::string>& siblings) {
  // The nodes opened for `n` come from it; what it encloses sets its own position.
  struct Restore {
    SourceRange& at;
    SourceRange outer;
    ~Restore() { at = outer; }
  } restore{at_, at_};
  if (n.range.valid()) at_ = n.range;
  switch (n.kind) {
    case split::IrNodeKind::Composite:
      return lowerComposite(n, siblings);
    case split::IrNodeKind::Decorator:
      return lowerDecorator(n, siblings);
    case split::IrNodeKind::IfThenElse:
    case split::IrNodeKind::WhileDoElse: {
      const bool is_if = n.kind == split::IrNodeKind::IfThenElse;
      const std::uint32_t i = open(is_if ? NodeKind::IfThenElse : NodeKind::WhileDoElse,
                                   is_if ? "if" : "while", siblings, n.doc);
      lowerChildren(n);
      return close(i);
    }
    case split::IrNodeKind::ForEach: {
      if (for_each_depth_ > 0) unsupported(n.range, "`for each` inside a `for each` body");
      const std::uint32_t i = open(NodeKind::ForEach, "ForEach", siblings, n.doc);
      spec_.nodes[i].mutableDetails().user_type = program_.hosts.at(n.robot).robot_type;
      ++for_each_depth_;
      lowerChildren(n);
      --for_each_depth_;
      return close(i);
    }
    case split::IrNodeKind::Subtree:
      return lowerSubtree(n, siblings);
    case split::IrNodeKind::Action:
    case split::IrNodeKind::Condition:
      return lowerCall(n, siblings);
    case split::IrNodeKind::Check: {
      if (std::optional<format::Value> v = expressions_.fold(*n.expr, n.instance)) {
        const bool ok = v->get<bool>() && *v->get<bool>();
        return close(
            open(ok ? NodeKind::AlwaysSuccess : NodeKind::AlwaysFailure, "check", siblings, n.doc));
      }
      return leafScript(NodeKind::Condition, "check", expressions_.condition(*n.expr, n.instance),
                        siblings, n.doc);
    }
    case split::IrNodeKind::Assign:
      return leafScript(NodeKind::Script, "set",
                        expressions_.assignment(*n.assign_target, *n.expr, n.instance), siblings,
                        n.doc);
    case split::IrNodeKind::ActionClient:
      return lowerClient(n, siblings);
    case split::IrNodeKind::ActionServer:
      return lowerServer(n, siblings);
    case split::IrNodeKind::ServerSet:
      return lowerServerSet(n, nullptr, siblings);
  }
}

// A robot's servers are independent: one goal's failure must not halt another's. Each server
// is `KeepRunningUntilFailure(ForceSuccess(server))` under a Parallel that therefore never
// ends: a server returns its goal's result for one tick, then waits again (RUNNING). The
// robot's `Fallback(ServerSet, R)` (eq. 3) is lowered per server as eq. 5 has it,
// `Fallback(server_j, R_j)`: a failed goal runs an instance of R of its own, while the other
// servers go on; its server takes its next goal when that recovery has ended.
void TreeLowering::lowerServerSet(const Node& n, const Node* recovery,
                                  std::set<std::string>& siblings) {
  if (recovery) {
    split::forEachNode(*recovery, [&](const Node& r) {
      if (r.kind == split::IrNodeKind::ActionClient || r.kind == split::IrNodeKind::ActionServer)
        unsupported(recovery->range,
                    "a recovery tree that uses another host, on a robot "
                    "serving several channels");
    });
  }
  const std::uint32_t i = open(NodeKind::Parallel, "servers", siblings, n.doc);
  spec_.nodes[i].count = -1;
  spec_.nodes[i].count2 = 1;
  std::set<std::string> servers;
  for (const split::NodePtr& c : n.children) {
    const std::uint32_t keep = open(NodeKind::KeepRunningUntilFailure, "serve", servers, {});
    std::set<std::string> one;
    const std::uint32_t force = open(NodeKind::ForceSuccess, "ForceSuccess", one, {});
    std::set<std::string> inner;
    if (recovery) {
      const std::uint32_t fallback = open(NodeKind::Fallback, "Fallback", inner, {});
      std::set<std::string> pair;
      lower(*c, pair);
      lower(*recovery, pair);
      close(fallback);
    } else {
      lower(*c, inner);
    }
    close(force);
    close(keep);
  }
  close(i);
}

void TreeLowering::lowerComposite(const Node& n, std::set<std::string>& siblings) {
  // SplitPass makes a robot with several servers and a recovery `Fallback(ServerSet, R)`.
  if (n.composite == ast::CompositeKind::Fallback && n.children.size() == 2 &&
      n.children[0]->kind == split::IrNodeKind::ServerSet) {
    return lowerServerSet(*n.children[0], n.children[1].get(), siblings);
  }
  NodeKind kind = NodeKind::Sequence;
  switch (n.composite) {
    case ast::CompositeKind::Sequence:
      kind = NodeKind::Sequence;
      break;
    case ast::CompositeKind::ReactiveSequence:
      kind = NodeKind::ReactiveSequence;
      break;
    case ast::CompositeKind::MemorySequence:
      kind = NodeKind::SequenceWithMemory;
      break;
    case ast::CompositeKind::Fallback:
      kind = NodeKind::Fallback;
      break;
    case ast::CompositeKind::ReactiveFallback:
      kind = NodeKind::ReactiveFallback;
      break;
    case ast::CompositeKind::Parallel:
      kind = NodeKind::Parallel;
      break;
    case ast::CompositeKind::ParallelAll:
      kind = NodeKind::ParallelAll;
      break;
    case ast::CompositeKind::Pipeline:
      kind = NodeKind::PipelineSequence;
      break;
    case ast::CompositeKind::RoundRobin:
      kind = NodeKind::RoundRobin;
      break;
    case ast::CompositeKind::Recovery:
      kind = NodeKind::Recovery;
      break;
  }
  const std::uint32_t i = open(kind, std::string(format::kindInfo(kind).name), siblings, n.doc);
  format::NodeSpec& spec = spec_.nodes[i];
  if (kind == NodeKind::Parallel) {
    spec.count = countArg(n, "success", -1);
    spec.count2 = countArg(n, "failure", 1);
  } else if (kind == NodeKind::ParallelAll) {
    spec.count = countArg(n, "max_failures", 1);
  } else if (kind == NodeKind::Recovery) {
    spec.count = countArg(n, "retries", 1);
  }
  lowerChildren(n);
  close(i);
}

void TreeLowering::lowerDecorator(const Node& n, std::set<std::string>& siblings) {
  NodeKind kind = NodeKind::Inverter;
  switch (n.decorator) {
    case ast::DecoratorKind::Repeat:
      kind = NodeKind::Repeat;
      break;
    case ast::DecoratorKind::Retry:
      kind = NodeKind::RetryUntilSuccessful;
      break;
    case ast::DecoratorKind::Invert:
      kind = NodeKind::Inverter;
      break;
    case ast::DecoratorKind::ForceSuccess:
      kind = NodeKind::ForceSuccess;
      break;
    case ast::DecoratorKind::ForceFailure:
      kind = NodeKind::ForceFailure;
      break;
    case ast::DecoratorKind::Timeout:
      kind = NodeKind::Timeout;
      break;
    case ast::DecoratorKind::Delay:
      kind = NodeKind::Delay;
      break;
    case ast::DecoratorKind::Once:
      kind = NodeKind::RunOnce;
      break;
    case ast::DecoratorKind::Throttle:
      kind = NodeKind::RateController;
      break;
    case ast::DecoratorKind::KeepRunning:
      kind = NodeKind::KeepRunningUntilFailure;
      break;
  }
  const std::uint32_t i = open(kind, std::string(format::kindInfo(kind).name), siblings, n.doc);
  switch (kind) {
    case NodeKind::Repeat:
    case NodeKind::RetryUntilSuccessful:
      spec_.nodes[i].count = countArg(n, "times", -1);
      break;
    case NodeKind::Timeout:
    case NodeKind::Delay:
    case NodeKind::RateController:
      spec_.nodes[i].duration = durationArg(n, "period");
      break;
    case NodeKind::RunOnce:
      spec_.nodes[i].flag = true;
      break;
    default:
      break;
  }
  if (n.children.size() == 1) {
    lowerChildren(n);
  } else {
    std::set<std::string> one;
    const std::uint32_t seq = open(NodeKind::Sequence, "Sequence", one, {});
    lowerChildren(n);
    close(seq);
  }
  close(i);
}

void TreeLowering::lowerCall(const Node& n, std::set<std::string>& siblings) {
  if ((n.name == "AlwaysSuccess" || n.name == "AlwaysFailure") && n.args.empty()) {
    return close(open(n.name == "AlwaysSuccess" ? NodeKind::AlwaysSuccess : NodeKind::AlwaysFailure,
                      n.name, siblings, n.doc));
  }
  const auto* decl = n.target && n.target->decl ? &n.target->decl->as<ast::ActionDecl>() : nullptr;
  if (n.name == "Wait" && decl && decl->ports.size() == 1 &&
      decl->ports[0].name.name == "duration") {
    const split::PortBinding* a = findArg(n, "duration");
    const ast::Expr* value = a ? a->value : decl->ports[0].default_value.get();
    std::optional<format::Value> v =
        value && n.ports_from_channel < 0 ? expressions_.fold(*value, n.instance) : std::nullopt;
    const auto* d = v ? v->get<format::Duration>() : nullptr;
    if (!d) unsupported(n.range, "`Wait` with a duration that is not a compile-time constant");
    const std::uint32_t i = open(NodeKind::Sleep, "Wait", siblings, n.doc);
    spec_.nodes[i].duration = *d;
    return close(i);
  }
  format::NodeDetails leaf;
  leaf.user_type = n.name;
  format::Expression prelude;
  for (const split::PortBinding& a : n.args) {
    if (!a.value || a.type.kind == TypeKind::Robot) continue;
    format::PortBinding b;
    b.port = a.port;
    if (n.ports_from_channel >= 0 && a.type.kind != TypeKind::Opaque) {
      b.slot = addSlot(channelSlotName(n.ports_from_channel, a.port), a.type, a.value->range);
    } else if (a.output || a.type.kind == TypeKind::Opaque) {
      b.slot = directSlot(*a.value, a.type, n.instance);
      if (b.slot < 0) {
        unsupported(a.value->range, fmt::format("output `{}` bound to `{}` (bind outputs to a "
                                                "variable of the port's type)",
                                                a.port, split::exprText(*a.value)));
      }
    } else if (std::optional<format::Value> v = expressions_.fold(*a.value, n.instance)) {
      b.constant = convertValue(std::move(*v), a.type);
    } else if ((b.slot = directSlot(*a.value, a.type, n.instance)) < 0) {
      if (!scalar(a.type))
        unsupported(a.value->range, "an array or opaque port argument that is not a variable");
      b.slot = addSlot(fmt::format("{}#{}.{}", n.name, n.id, a.port), a.type, a.value->range);
      expressions_.appendStore(prelude, b.slot, a.type, *a.value, n.instance);
      prelude.source +=
          (prelude.source.empty() ? "" : "; ") + a.port + " = " + split::exprText(*a.value);
    }
    leaf.ports.push_back(std::move(b));
  }
  std::set<std::string> inner;
  // Node 0 is the root, so an index cannot stand for "no binding node".
  std::optional<std::uint32_t> bound;
  if (!prelude.code.empty())
    bound = openBinding(n.name, "arguments", std::move(prelude), siblings, inner, {});
  const std::uint32_t i = open(NodeKind::UserNode, n.name, bound ? inner : siblings, n.doc);
  format::NodeDetails& details = spec_.nodes[i].mutableDetails();
  details.user_type = std::move(leaf.user_type);
  details.ports = std::move(leaf.ports);
  close(i);
  if (bound) close(*bound);
}

void TreeLowering::lowerSubtree(const Node& n, std::set<std::string>& siblings) {
  const std::uint32_t body = n.body_instance;
  const std::string label = fmt::format("{}#{}", n.name, ++instance_counts_[n.name]);
  instance_names_[body] = label;
  if (for_each_depth_ > 0) body_instances_.insert(body);
  format::Expression enter;
  auto note = [&](const std::string& text) {
    enter.source += (enter.source.empty() ? "" : "; ") + text;
  };
  for (const split::PortBinding& a : n.args) {
    if (!a.value || a.type.kind == TypeKind::Robot) continue;
    const ParamKey key{body, a.port};
    if (n.ports_from_channel >= 0 && a.type.kind != TypeKind::Opaque) {
      param_slots_[key] =
          addSlot(channelSlotName(n.ports_from_channel, a.port), a.type, a.value->range);
      continue;
    }
    const bool constant = !a.output && expressions_.fold(*a.value, n.instance).has_value();
    if (constant) {
      param_values_[key] = {a.value, n.instance};
      continue;
    }
    // An output parameter is the caller's variable. An input is its value at the call
    // (docs/language.md), so an input bound to a variable is copied on entry (an array
    // whole): the body does not see writes to that variable through the input, as it cannot
    // when the call is split and the input travels in the command. An opaque input is
    // shared: it never travels, and the machine cannot copy it.
    const std::int32_t direct = directSlot(*a.value, a.type, n.instance);
    if (direct >= 0 && (a.output || a.type.kind == TypeKind::Opaque)) {
      param_slots_[key] = direct;
      continue;
    }
    if (a.output || (!scalar(a.type) && direct < 0)) {
      unsupported(a.value->range, fmt::format("parameter `{}` bound to `{}` (bind it to a "
                                              "variable of its type)",
                                              a.port, split::exprText(*a.value)));
    }
    const std::int32_t slot = addSlot(label + "." + a.port, a.type, a.value->range);
    param_slots_[key] = slot;
    expressions_.appendStore(enter, slot, a.type, *a.value, n.instance);
    note(a.port + " = " + split::exprText(*a.value));
  }
  for (const ast::LocalVarStmt* l : program_.instances.at(body).locals) {
    const Type& type = l->symbol->type;
    std::optional<format::Value> init =
        l->var.init ? expressions_.fold(*l->var.init, body) : std::nullopt;
    if (l->var.init && !init && !scalar(type) &&
        (type.kind == TypeKind::Opaque || l->var.init->kind != ast::ExprKind::Name)) {
      unsupported(l->var.init->range,
                  "an array initialised by an expression (name an array variable or constant)");
    }
    const std::string name = label + "." + l->var.name.name;
    const std::int32_t slot = addSlot(name, type, l->range, init ? *init : format::Value{});
    vars_[{body, l->symbol}] = slot;
    if (!l->var.init || type.kind == TypeKind::Opaque) continue;
    // Every entry sets a local to its initial value, an array one too: copied from the
    // variable or constant it names, or from a slot that holds its constant value.
    if (scalar(type) || l->var.init->kind == ast::ExprKind::Name) {
      expressions_.appendStore(enter, slot, type, *l->var.init, body);
    } else {
      const std::int32_t initial = addSlot(name + ".init", type, l->range, *init);
      ExpressionLowering::appendSlotCopy(enter, slot, initial);
    }
    note(l->var.name.name + " = " + split::exprText(*l->var.init));
  }
  std::set<std::string> inner;
  if (enter.code.empty()) {
    const std::uint32_t i = open(NodeKind::Sequence, label, siblings, n.doc);
    lowerBody(n, inner);
    return close(i);
  }
  // The instance's status is its body's, whatever `enter` does (see openBinding). The body
  // stays a Sequence, as it is on a robot that serves the call, where nothing is computed.
  const std::uint32_t i = openBinding(label, "enter", std::move(enter), siblings, inner, n.doc);
  const std::uint32_t sequence = open(NodeKind::Sequence, "body", inner, {});
  std::set<std::string> statements;
  lowerBody(n, statements);
  close(sequence);
  close(i);
}

void TreeLowering::lowerBody(const Node& n, std::set<std::string>& siblings) {
  for (const split::NodePtr& c : n.children) lower(*c, siblings);
  if (n.children.empty()) close(open(NodeKind::AlwaysSuccess, "empty", siblings, {}));
}

void TreeLowering::lowerClient(const Node& n, std::set<std::string>& siblings) {
  const split::Channel& ch = program_.channels.at(static_cast<std::size_t>(n.channel));
  format::ChannelSpec spec;
  spec.name = ch.channel_name;
  spec.role = format::ChannelRole::Client;
  format::Expression command;
  for (const split::Field& f : ch.command) {
    std::int32_t slot = f.source ? directSlot(*f.source, f.type, f.instance) : -1;
    if (slot < 0) {
      std::optional<format::Value> v =
          f.source ? expressions_.fold(*f.source, f.instance) : std::nullopt;
      slot =
          addSlot(channelSlotName(n.channel, f.name), f.type, ch.range, v ? *v : format::Value{});
      if (!v && f.source) {
        if (!scalar(f.type))
          unsupported(f.source->range, "an array or opaque command value that is not a variable");
        expressions_.appendStore(command, slot, f.type, *f.source, f.instance);
        command.source +=
            (command.source.empty() ? "" : "; ") + f.name + " = " + split::exprText(*f.source);
      }
    }
    spec.command_slots.push_back(slot);
  }
  for (const split::Field& f : ch.state) {
    const std::int32_t slot = f.source ? directSlot(*f.source, f.type, f.instance) : -1;
    if (slot < 0) {
      unsupported(
          f.source ? f.source->range : ch.range,
          fmt::format("state value `{}` is not written back to a variable of its type", f.name));
    }
    spec.state_slots.push_back(slot);
  }
  const auto channel = static_cast<std::int32_t>(spec_.channels.size());
  spec_.channels.push_back(std::move(spec));
  std::set<std::string> inner;
  // Node 0 is the root, so an index cannot stand for "no binding node".
  std::optional<std::uint32_t> bound;
  if (!command.code.empty())
    bound = openBinding(ch.name, "command", std::move(command), siblings, inner, {});
  const std::uint32_t i = open(NodeKind::ActionClient, ch.name, bound ? inner : siblings, n.doc);
  spec_.nodes[i].channel = channel;
  close(i);
  if (bound) close(*bound);
}

void TreeLowering::lowerServer(const Node& n, std::set<std::string>& siblings) {
  const split::Channel& ch = program_.channels.at(static_cast<std::size_t>(n.channel));
  const bool call = !n.children.empty() && n.children[0]->ports_from_channel == n.channel;
  format::ChannelSpec spec;
  spec.name = ch.channel_name;
  spec.role = format::ChannelRole::Server;
  auto field_slot = [&](const split::Field& f) {
    const std::int32_t slot = addSlot(channelSlotName(n.channel, f.name), f.type, ch.range);
    // A cut that is not a call reads and writes the caller's variables: here they are the
    // channel's slots.
    if (!call && f.source && f.source->kind == ast::ExprKind::Name) {
      const Symbol* sym = f.source->as<ast::NameExpr>().symbol;
      if (sym->kind == SymbolKind::Param)
        param_slots_[{f.instance, sym->name}] = slot;
      else
        vars_[{sym->kind == SymbolKind::GlobalVar ? 0u : f.instance, sym}] = slot;
    }
    return slot;
  };
  for (const split::Field& f : ch.command) spec.command_slots.push_back(field_slot(f));
  for (const split::Field& f : ch.state) spec.state_slots.push_back(field_slot(f));
  const auto channel = static_cast<std::int32_t>(spec_.channels.size());
  spec_.channels.push_back(std::move(spec));
  const std::uint32_t i = open(NodeKind::ServerRoot, ch.name, siblings, n.doc);
  spec_.nodes[i].channel = channel;
  lowerChildren(n);
  close(i);
}

}  // namespace canopy::lower
