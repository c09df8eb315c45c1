#include "canopy/format/tree_spec.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <unordered_map>
#include <unordered_set>

#include "canopy/format/detail/spec_check.h"
#include "text_util.h"

namespace canopy::format {

const NodeDetails NodeSpec::kNoDetails{};
// The size every loading pass streams through (see NodeSpec); 80 with libstdc++'s strings.
static_assert(sizeof(NodeSpec) <= 80, "a field added to NodeSpec belongs in NodeDetails?");

NodeDetails& NodeSpec::mutableDetails() {
  if (!details_) details_ = std::make_unique<NodeDetails>();
  return *details_;
}

NodeSpec::NodeSpec(const NodeSpec& other)
    : kind(other.kind),
      flag(other.flag),
      end(other.end),
      name(other.name),
      count(other.count),
      count2(other.count2),
      duration(other.duration),
      expression(other.expression),
      channel(other.channel),
      details_(other.details_ ? std::make_unique<NodeDetails>(*other.details_) : nullptr) {}

NodeSpec& NodeSpec::operator=(const NodeSpec& other) {
  if (this != &other) *this = NodeSpec(other);
  return *this;
}

bool operator==(const NodeSpec& a, const NodeSpec& b) {
  return a.kind == b.kind && a.flag == b.flag && a.end == b.end && a.name == b.name &&
         a.count == b.count && a.count2 == b.count2 && a.duration == b.duration &&
         a.expression == b.expression && a.channel == b.channel && a.details() == b.details();
}

std::int32_t BlackboardSpec::find(std::string_view name) const {
  for (std::size_t i = 0; i < slots.size(); ++i) {
    if (slots[i].name == name) return static_cast<std::int32_t>(i);
  }
  return -1;
}

namespace detail {

std::int64_t resolveThreshold(std::int64_t threshold, std::int64_t children) {
  return threshold < 0 ? std::max<std::int64_t>(children + threshold + 1, 0) : threshold;
}

bool plainWord(std::string_view w) {
  return !w.empty() && std::none_of(w.begin(), w.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return u <= ' ' || u == 0x7f;
  });
}

std::int64_t childCount(const TreeSpec& spec, std::uint32_t i) {
  std::int64_t count = 0;
  for (std::uint32_t c = i + 1; c < spec.nodes[i].end; c = spec.nodes[c].end) ++count;
  return count;
}

namespace {

std::string describeNode(const TreeSpec& spec, std::uint32_t i) {
  return fmt::format("node {} '{}' ({})", i, spec.nodes[i].name, kindInfo(spec.nodes[i].kind).name);
}

void checkBlackboard(const BlackboardSpec& bb) {
  std::unordered_set<std::string_view> names;
  for (const SlotSpec& s : bb.slots) {
    if (!plainWord(s.name)) {
      throw SpecError(
          fmt::format("blackboard slot '{}': a name has no blanks or control "
                      "characters",
                      s.name));
    }
    if (!names.insert(s.name).second) {
      throw SpecError(fmt::format("blackboard slot '{}' is declared twice", s.name));
    }
    if (s.type.base == BaseType::Opaque) {
      if (s.type.is_array) throw SpecError(fmt::format("slot '{}': no opaque arrays", s.name));
      if (s.opaque_type.empty()) {
        throw SpecError(fmt::format("opaque slot '{}' names no type", s.name));
      }
      if (!s.initial.empty()) {
        throw SpecError(fmt::format("opaque slot '{}' cannot have an initial value", s.name));
      }
      continue;
    }
    if (s.initial.empty()) continue;
    const ValueType held = *s.initial.type();
    const bool widened =
        s.type == ValueType{BaseType::Float, false} && held == ValueType{BaseType::Int, false};
    if (held != s.type && !widened) {
      throw SpecError(fmt::format("slot '{}' is {} but its initial value is {}", s.name,
                                  typeName(s.type), typeName(held)));
    }
  }
}

/// A hash of a node name from its length and its first and last eight bytes: names are short,
/// and std::hash (a byte loop) showed in the load profile. Collisions only cost a comparison.
std::size_t nameHash(std::string_view name) {
  std::uint64_t head = 0, tail = 0;
  const std::size_t n = name.size();
  if (n >= 8) {
    std::memcpy(&head, name.data(), 8);
    std::memcpy(&tail, name.data() + n - 8, 8);
  } else {
    std::memcpy(&head, name.data(), n);
  }
  std::uint64_t h = (head * 0x9E3779B97F4A7C15ull) ^ (tail * 0xC2B2AE3D27D4EB4Full) ^ n;
  h ^= h >> 31;
  return static_cast<std::size_t>(h * 0xff51afd7ed558ccdull >> 16);
}

void checkSlotIndex(const TreeSpec& spec, std::int32_t slot, const std::string& where) {
  if (slot < 0 || static_cast<std::size_t>(slot) >= spec.blackboard.slots.size()) {
    throw SpecError(fmt::format("{}: slot {} does not exist", where, slot));
  }
}

void checkNode(const TreeSpec& spec, std::uint32_t i, std::int64_t children,
               std::vector<int>& channel_users) {
  const NodeSpec& n = spec.nodes[i];
  const KindInfo& k = kindInfo(n.kind);
  if (children < k.min_children || (k.max_children >= 0 && children > k.max_children)) {
    throw SpecError(fmt::format(
        "{} has {} children; it takes {}{}", describeNode(spec, i), children, k.min_children,
        k.max_children < 0                 ? " or more"
        : k.max_children == k.min_children ? ""
                                           : fmt::format(" to {}", k.max_children)));
  }
  if (k.uses_expression &&
      (n.expression < 0 || static_cast<std::size_t>(n.expression) >= spec.expressions.size())) {
    throw SpecError(fmt::format("{} refers to expression {}, which does not exist",
                                describeNode(spec, i), n.expression));
  }
  if (k.uses_channel) {
    if (n.channel < 0 || static_cast<std::size_t>(n.channel) >= spec.channels.size()) {
      throw SpecError(fmt::format("{} refers to channel {}, which does not exist",
                                  describeNode(spec, i), n.channel));
    }
    const ChannelSpec& ch = spec.channels[static_cast<std::size_t>(n.channel)];
    const ChannelRole want =
        n.kind == NodeKind::ActionClient ? ChannelRole::Client : ChannelRole::Server;
    if (ch.role != want) {
      throw SpecError(
          fmt::format("{} uses channel '{}' of the wrong role", describeNode(spec, i), ch.name));
    }
    if (channel_users[static_cast<std::size_t>(n.channel)]++ > 0) {
      throw SpecError(fmt::format("{}: channel '{}' is already used by another node",
                                  describeNode(spec, i), ch.name));
    }
  }
  // Only the kinds that read them may carry a type and port bindings: what no one reads, a
  // writer would not write back either.
  if (!n.userType().empty() && !plainWord(n.userType())) {
    throw SpecError(fmt::format("{}: type '{}' has blanks or control characters",
                                describeNode(spec, i), n.userType()));
  }
  if (!n.userType().empty() && n.kind != NodeKind::UserNode && n.kind != NodeKind::ForEach) {
    throw SpecError(
        fmt::format("{} takes no type (only user nodes and ForEach do)", describeNode(spec, i)));
  }
  if (!n.ports().empty() && n.kind != NodeKind::UserNode) {
    throw SpecError(
        fmt::format("{} takes no port bindings (only user nodes do)", describeNode(spec, i)));
  }
  switch (n.kind) {
    case NodeKind::Parallel: {
      const std::int64_t success = resolveThreshold(n.count, children);
      const std::int64_t failure = resolveThreshold(n.count2, children);
      if (success > children || failure > children) {
        throw SpecError(fmt::format("{}: thresholds success={} failure={} exceed its {} children",
                                    describeNode(spec, i), n.count, n.count2, children));
      }
      break;
    }
    case NodeKind::ParallelAll:
      if (resolveThreshold(n.count, children) > children) {
        throw SpecError(fmt::format("{}: max_failures={} exceeds its {} children",
                                    describeNode(spec, i), n.count, children));
      }
      break;
    case NodeKind::UserNode:
      if (n.userType().empty()) {
        throw SpecError(fmt::format("{} names no user node type", describeNode(spec, i)));
      }
      for (const PortBinding& p : n.ports()) {
        if (p.slot >= 0) {
          if (static_cast<std::size_t>(p.slot) >= spec.blackboard.slots.size()) {
            checkSlotIndex(spec, p.slot,
                           fmt::format("{} port '{}'", describeNode(spec, i), p.port));
          }
        } else if (p.constant.empty()) {
          throw SpecError(
              fmt::format("{} port '{}' is bound to nothing", describeNode(spec, i), p.port));
        }
      }
      break;
    case NodeKind::ForEach:
      if (n.userType().empty()) {
        throw SpecError(fmt::format("{} names no robot type", describeNode(spec, i)));
      }
      break;
    default:
      break;
  }
}

/// What the verifier's verdict depends on: the use, the opcodes and operands and the number of
/// string constants; not the immediates, which are constants, except where an instruction keeps
/// a slot there (CopyArray's source).
std::int64_t shapeOperand(const Instr& in) {
  return in.op == Op::CopyArray ? in.imm : 0;
}

std::uint64_t shapeKey(const Expression& e, bool condition) {
  std::uint64_t h = (e.strings.size() << 1) | (condition ? 1 : 0);
  for (const Instr& in : e.code) {
    h = (h ^ (static_cast<std::uint64_t>(in.op) |
              (static_cast<std::uint64_t>(static_cast<std::uint32_t>(in.arg)) << 8) |
              (static_cast<std::uint64_t>(shapeOperand(in)) << 40))) *
        0x9E3779B97F4A7C15ull;
  }
  return h ^ (h >> 29);
}

bool sameShape(const Expression& a, const Expression& b) {
  if (a.code.size() != b.code.size() || a.strings.size() != b.strings.size()) return false;
  for (std::size_t i = 0; i < a.code.size(); ++i) {
    if (a.code[i].op != b.code[i].op || a.code[i].arg != b.code[i].arg ||
        shapeOperand(a.code[i]) != shapeOperand(b.code[i])) {
      return false;
    }
  }
  return true;
}

/// The names of one parent's children: an open-addressing set sized for them, reused by every
/// parent at the same depth (no allocation per name).
class NameSet {
 public:
  void reset(std::size_t children) {
    for (const std::uint32_t at : used_) table_[at] = std::string_view();
    used_.clear();
    std::size_t size = 4;
    while (size < children * 2) size *= 2;
    if (table_.size() < size) table_.assign(size, std::string_view());
    mask_ = size - 1;
  }
  /// False if `name` is in the set already.
  bool insert(std::string_view name) {
    std::size_t at = nameHash(name) & mask_;
    while (!table_[at].empty()) {
      if (table_[at] == name) return false;
      at = (at + 1) & mask_;
    }
    table_[at] = name;
    used_.push_back(static_cast<std::uint32_t>(at));
    return true;
  }

 private:
  std::vector<std::string_view> table_;
  std::vector<std::uint32_t> used_;
  std::size_t mask_ = 0;
};

/// validateTree's expression checks, node by node. Compiled trees repeat a few expression
/// shapes, one per instance of a subtree, differing only in constants: each shape is verified
/// once.
class ExpressionCheck {
 public:
  ExpressionCheck(const TreeSpec& spec, std::vector<std::int32_t>* depths)
      : spec_(spec), depths_(depths) {
    if (depths_) depths_->assign(spec.expressions.size(), -1);
  }

  /// Node i is a Condition or a Script whose expression index checkNode accepted.
  void node(std::uint32_t i) {
    const NodeSpec& n = spec_.nodes[i];
    const auto e = static_cast<std::size_t>(n.expression);
    const Expression& expr = spec_.expressions[e];
    const bool condition = n.kind == NodeKind::Condition;
    const std::uint64_t key = shapeKey(expr, condition);
    const auto seen = shapes_.find(key);
    try {
      int depth = 0;
      if (seen != shapes_.end() && seen->second.condition == condition &&
          sameShape(spec_.expressions[seen->second.expression], expr)) {
        depth = seen->second.depth;
      } else {
        depth = verifyExpression(expr, spec_.blackboard,
                                 condition ? ExpressionUse::Condition : ExpressionUse::Script);
        shapes_.emplace(key, Verified{e, condition, depth});
      }
      if (!depths_) return;
      const bool pops = std::any_of(expr.code.begin(), expr.code.end(),
                                    [](const Instr& in) { return in.op == Op::Pop; });
      // Two nodes sharing one expression as a condition and as a script keep it unsealed.
      auto& d = (*depths_)[e];
      d = pops || (d >= 0 && d != depth) ? -1 : depth;
    } catch (const SpecError& error) {
      throw SpecError(fmt::format("node {} '{}': {}", i, n.name, error.what()));
    }
  }

 private:
  struct Verified {
    std::size_t expression;
    bool condition;
    int depth;
  };
  const TreeSpec& spec_;
  std::vector<std::int32_t>* depths_;
  std::unordered_map<std::uint64_t, Verified> shapes_;
};

/// Four independent multiply-xor lanes that rotate with every word (so they stay in registers
/// and four multiplies overlap), fed with the fields the engine's memory safety rests on (see
/// SpecSeal) in a fixed order: head, nodes, expressions. validateAndSeal feeds the nodes from
/// its checking pass, SealAccess::fingerprint from a pass of its own.
class Fingerprint {
 public:
  void add(std::uint64_t v) {
    const std::uint64_t h = (a_ ^ v) * 0x9E3779B97F4A7C15ull;
    a_ = b_;
    b_ = c_;
    c_ = d_;
    d_ = h ^ (h >> 29);
  }
  std::uint64_t value() const {
    std::uint64_t out = 0;
    for (const std::uint64_t h : {a_, b_, c_, d_}) out = (out ^ h) * 0xff51afd7ed558ccdull;
    return out;
  }

  /// Sizes, slots and channels.
  void addHead(const TreeSpec& spec) {
    add(pack(spec.version, spec.nodes.size()));
    add(pack(spec.expressions.size(), spec.channels.size()));
    add(spec.blackboard.slots.size());
    for (const SlotSpec& s : spec.blackboard.slots) {
      add(pack(static_cast<int>(s.type.base) | (s.type.is_array ? 256 : 0),
               static_cast<std::int64_t>(s.initial.storage().index()) | (s.is_parameter ? 256 : 0) |
                   (s.opaque_type.empty() ? 512 : 0)));
    }
    for (const ChannelSpec& ch : spec.channels) {
      add(pack(static_cast<int>(ch.role), ch.command_slots.size()));
      add(ch.state_slots.size());
      for (const std::int32_t slot : ch.command_slots) add(static_cast<std::uint32_t>(slot));
      for (const std::int32_t slot : ch.state_slots) add(static_cast<std::uint32_t>(slot));
    }
  }

  void addNode(const NodeSpec& n) {
    // Zero parameters and no ports (most nodes) add nothing: two words for a typical node.
    const bool params = (n.count | n.count2 | n.duration.count()) != 0;
    add(pack(static_cast<int>(n.kind) | (n.flag ? 256 : 0) | (n.userType().empty() ? 512 : 0) |
                 (params ? 1024 : 0) | (n.ports().empty() ? 0 : 2048),
             n.end));
    add(pack(n.expression, n.channel));
    if (params) {
      add(static_cast<std::uint64_t>(n.count));
      add(static_cast<std::uint64_t>(n.count2));
      add(static_cast<std::uint64_t>(n.duration.count()));
    }
    if (n.ports().empty()) return;
    add(n.ports().size());
    for (const PortBinding& p : n.ports()) {
      add(pack(p.slot, static_cast<std::int64_t>(p.constant.storage().index())));
    }
  }

  void addExpressions(const TreeSpec& spec) {
    for (const Expression& e : spec.expressions) {
      add(pack(e.code.size(), e.strings.size()));
      for (const Instr& in : e.code) {
        // Every field, the immediate too: an instruction may keep an index there.
        add(pack(
            static_cast<int>(in.op) | (static_cast<int>(in.slot_base) << 8) | (in.padding << 16),
            in.arg));
        add(static_cast<std::uint64_t>(in.imm));
      }
    }
  }

 private:
  static std::uint64_t pack(std::int64_t lo, std::int64_t hi) {
    return static_cast<std::uint32_t>(lo) | (static_cast<std::uint64_t>(hi) << 32);
  }
  std::uint64_t a_ = 1, b_ = 2, c_ = 3, d_ = 4;
};

void checkOrigins(const TreeSpec& spec) {
  if (spec.sources.empty() != spec.origins.empty() ||
      (!spec.origins.empty() && spec.origins.size() != spec.nodes.size())) {
    throw SpecError(fmt::format(
        "the tree has {} nodes, {} node origins and {} source files: origins come with their "
        "files, one per node",
        spec.nodes.size(), spec.origins.size(), spec.sources.size()));
  }
  for (const std::string& file : spec.sources) {
    if (file.empty() || file.find_first_of("\n\r") != std::string::npos) {
      throw SpecError("a source file's name is empty or spans lines");
    }
  }
  for (std::size_t i = 0; i < spec.origins.size(); ++i) {
    const NodeOrigin& o = spec.origins[i];
    if (o.line != 0 && o.file >= spec.sources.size()) {
      throw SpecError(fmt::format("node {} '{}': its origin names source {}, and there are {}", i,
                                  spec.nodes[i].name, o.file + 1, spec.sources.size()));
    }
  }
}

/// Every check, in one pre-order pass over the nodes (each pass streams through them all, and
/// that is most of what checking costs): nesting, names, each node's own rules, sibling names
/// when asked, expressions and the seal's fingerprint when given.
void checkNodes(const TreeSpec& spec, bool check_sibling_names, ExpressionCheck* expressions,
                Fingerprint* fingerprint) {
  if (spec.version != kTreeSpecVersion) {
    throw SpecError(fmt::format("tree spec version {} is not supported (this runtime reads {})",
                                spec.version, kTreeSpecVersion));
  }
  if (spec.nodes.empty()) throw SpecError("the tree has no nodes");
  checkBlackboard(spec.blackboard);
  for (const ChannelSpec& ch : spec.channels) {
    if (!plainWord(ch.name)) {
      throw SpecError(
          fmt::format("channel '{}': a name has no blanks or control characters", ch.name));
    }
    for (std::int32_t s : ch.command_slots) checkSlotIndex(spec, s, "channel '" + ch.name + "'");
    for (std::int32_t s : ch.state_slots) checkSlotIndex(spec, s, "channel '" + ch.name + "'");
  }
  const std::uint32_t n = static_cast<std::uint32_t>(spec.nodes.size());
  if (spec.nodes[0].end != n) throw SpecError("the root's subtree must span every node");
  checkOrigins(spec);
  if (fingerprint) fingerprint->addHead(spec);
  struct Open {
    std::uint32_t node;
    std::uint32_t end;
    bool names;  ///< Its children's names go into names[depth].
  };
  std::vector<Open> open;  // the enclosing subtrees
  std::vector<NameSet> names;
  std::vector<int> channel_users(spec.channels.size(), 0);
  for (std::uint32_t i = 0; i < n; ++i) {
    const NodeSpec& node = spec.nodes[i];
    if (static_cast<int>(node.kind) >= kNodeKindCount) {
      throw SpecError(fmt::format("node {} has unknown kind {}", i, static_cast<int>(node.kind)));
    }
    while (!open.empty() && open.back().end <= i) open.pop_back();
    if (node.end <= i || node.end > n || (!open.empty() && node.end > open.back().end)) {
      throw SpecError(
          fmt::format("{}: end {} breaks the pre-order nesting", describeNode(spec, i), node.end));
    }
    if (!plainWord(node.name) || node.name.find('/') != std::string::npos) {
      throw SpecError(fmt::format(
          "node {}: name '{}' must be non-empty without '/', blanks or control characters", i,
          node.name));
    }
    const std::size_t depth = open.size();
    if (!open.empty() && open.back().names && !names[depth - 1].insert(node.name)) {
      throw SpecError(fmt::format("{} has two children named '{}'",
                                  describeNode(spec, open.back().node), node.name));
    }
    const std::int64_t children = childCount(spec, i);
    const bool track = check_sibling_names && children >= 2;
    if (track) {
      if (names.size() <= depth) names.resize(depth + 1);
      names[depth].reset(static_cast<std::size_t>(children));
    }
    open.push_back({i, node.end, track});
    checkNode(spec, i, children, channel_users);
    if (expressions && (node.kind == NodeKind::Condition || node.kind == NodeKind::Script)) {
      expressions->node(i);
    }
    if (fingerprint) fingerprint->addNode(node);
  }
  if (fingerprint) fingerprint->addExpressions(spec);
}

}  // namespace

void checkStructure(const TreeSpec& spec, bool check_sibling_names) {
  checkNodes(spec, check_sibling_names, nullptr, nullptr);
}

void SealAccess::validateAndSeal(TreeSpec& spec) {
  std::vector<std::int32_t> depths;
  ExpressionCheck expressions(spec, &depths);
  Fingerprint f;
  checkNodes(spec, true, &expressions, &f);
  spec.seal.depths_ = std::move(depths);
  spec.seal.fingerprint_ = f.value();
  spec.seal.valid_ = true;
}

std::uint64_t SealAccess::fingerprint(const TreeSpec& spec) {
  Fingerprint f;
  f.addHead(spec);
  for (const NodeSpec& n : spec.nodes) f.addNode(n);
  f.addExpressions(spec);
  return f.value();
}

}  // namespace detail

bool SpecSeal::covers(const TreeSpec& spec) const {
  return valid_ && fingerprint_ == detail::SealAccess::fingerprint(spec);
}

void validateTree(const TreeSpec& spec) {
  detail::ExpressionCheck expressions(spec, nullptr);
  detail::checkNodes(spec, true, &expressions, nullptr);
}

TreeBuilder::TreeBuilder(std::string host) {
  spec_.host = std::move(host);
}

TreeBuilder& TreeBuilder::tickPeriod(Duration period) {
  spec_.tick_period = period;
  return *this;
}

TreeBuilder& TreeBuilder::slot(std::string name, Value initial) {
  if (initial.empty()) throw SpecError(fmt::format("slot '{}' needs a value or a type", name));
  const ValueType type = *initial.type();
  return slot(std::move(name), type, std::move(initial));
}

TreeBuilder& TreeBuilder::slot(std::string name, ValueType type, Value initial) {
  if (spec_.blackboard.find(name) >= 0) {
    throw SpecError(fmt::format("slot '{}' is declared twice", name));
  }
  spec_.blackboard.slots.push_back({std::move(name), type, {}, std::move(initial), false});
  return *this;
}

TreeBuilder& TreeBuilder::opaqueSlot(std::string name, std::string opaque_type) {
  slot(std::move(name), ValueType{BaseType::Opaque, false});
  spec_.blackboard.slots.back().opaque_type = std::move(opaque_type);
  return *this;
}

TreeBuilder& TreeBuilder::parameter(std::string name, Value initial) {
  slot(std::move(name), std::move(initial));
  spec_.blackboard.slots.back().is_parameter = true;
  return *this;
}

TreeBuilder& TreeBuilder::channel(std::string name, ChannelRole role,
                                  const std::vector<std::string>& command_slots,
                                  const std::vector<std::string>& state_slots) {
  ChannelSpec ch{std::move(name), role, {}, {}};
  auto resolve = [&](const std::string& slot_name) {
    const std::int32_t s = spec_.blackboard.find(slot_name);
    if (s < 0) throw SpecError(fmt::format("channel '{}': no slot '{}'", ch.name, slot_name));
    return s;
  };
  for (const auto& s : command_slots) ch.command_slots.push_back(resolve(s));
  for (const auto& s : state_slots) ch.state_slots.push_back(resolve(s));
  spec_.channels.push_back(std::move(ch));
  return *this;
}

NodeSpec& TreeBuilder::open(NodeKind kind, std::string name) {
  if (!spec_.nodes.empty() && open_.empty()) {
    throw SpecError(fmt::format("node '{}' would be a second root", name));
  }
  const auto index = static_cast<std::uint32_t>(spec_.nodes.size());
  NodeSpec& n = spec_.nodes.emplace_back();
  n.kind = kind;
  n.name = std::move(name);
  for (const KindParam& p : kindInfo(kind).params) {
    switch (p.field) {
      case ParamField::Count:
        n.count = p.default_value;
        break;
      case ParamField::Count2:
        n.count2 = p.default_value;
        break;
      case ParamField::Flag:
        n.flag = p.default_value != 0;
        break;
      case ParamField::Duration:
        n.duration = Duration{p.default_value};
        break;
    }
  }
  if (kindInfo(kind).category == KindCategory::Leaf) {
    n.end = index + 1;
  } else {
    open_.push_back(index);
  }
  return n;
}

void TreeBuilder::closeFinishedDecorators() {
  while (!open_.empty()) {
    const std::uint32_t top = open_.back();
    if (kindInfo(spec_.nodes[top].kind).category != KindCategory::Decorator) return;
    if (spec_.nodes.size() <= top + 1) return;  // still waiting for its child
    closeNode();
  }
}

void TreeBuilder::closeNode() {
  spec_.nodes[open_.back()].end = static_cast<std::uint32_t>(spec_.nodes.size());
  open_.pop_back();
}

TreeBuilder& TreeBuilder::node(NodeKind kind, std::string name) {
  open(kind, std::move(name));
  if (kindInfo(kind).category == KindCategory::Leaf) closeFinishedDecorators();
  return *this;
}

TreeBuilder& TreeBuilder::doc(std::string text) {
  if (spec_.nodes.empty()) throw SpecError("doc() before any node");
  spec_.nodes.back().mutableDetails().doc = std::move(text);
  return *this;
}

TreeBuilder& TreeBuilder::end() {
  if (open_.empty()) throw SpecError("end() with no open composite");
  const NodeSpec& top = spec_.nodes[open_.back()];
  if (kindInfo(top.kind).category == KindCategory::Decorator) {
    throw SpecError(fmt::format("end() while decorator '{}' still has no child", top.name));
  }
  closeNode();
  closeFinishedDecorators();
  return *this;
}

TreeBuilder& TreeBuilder::sequenceWithMemory(std::string name) {
  return node(NodeKind::SequenceWithMemory, std::move(name));
}
TreeBuilder& TreeBuilder::reactiveSequence(std::string name) {
  return node(NodeKind::ReactiveSequence, std::move(name));
}
TreeBuilder& TreeBuilder::reactiveFallback(std::string name) {
  return node(NodeKind::ReactiveFallback, std::move(name));
}
TreeBuilder& TreeBuilder::parallel(std::string name, std::int64_t success_threshold,
                                   std::int64_t failure_threshold) {
  NodeSpec& n = open(NodeKind::Parallel, std::move(name));
  n.count = success_threshold;
  n.count2 = failure_threshold;
  return *this;
}
TreeBuilder& TreeBuilder::parallelAll(std::string name, std::int64_t max_failures) {
  open(NodeKind::ParallelAll, std::move(name)).count = max_failures;
  return *this;
}
TreeBuilder& TreeBuilder::ifThenElse(std::string name) {
  return node(NodeKind::IfThenElse, std::move(name));
}
TreeBuilder& TreeBuilder::whileDoElse(std::string name) {
  return node(NodeKind::WhileDoElse, std::move(name));
}
TreeBuilder& TreeBuilder::recovery(std::string name, std::int64_t number_of_retries) {
  open(NodeKind::Recovery, std::move(name)).count = number_of_retries;
  return *this;
}
TreeBuilder& TreeBuilder::pipelineSequence(std::string name) {
  return node(NodeKind::PipelineSequence, std::move(name));
}
TreeBuilder& TreeBuilder::roundRobin(std::string name) {
  return node(NodeKind::RoundRobin, std::move(name));
}
TreeBuilder& TreeBuilder::inverter(std::string name) {
  return node(NodeKind::Inverter, std::move(name));
}
TreeBuilder& TreeBuilder::forceSuccess(std::string name) {
  return node(NodeKind::ForceSuccess, std::move(name));
}
TreeBuilder& TreeBuilder::forceFailure(std::string name) {
  return node(NodeKind::ForceFailure, std::move(name));
}
TreeBuilder& TreeBuilder::repeat(std::string name, std::int64_t cycles) {
  open(NodeKind::Repeat, std::move(name)).count = cycles;
  return *this;
}
TreeBuilder& TreeBuilder::retry(std::string name, std::int64_t attempts) {
  open(NodeKind::RetryUntilSuccessful, std::move(name)).count = attempts;
  return *this;
}
TreeBuilder& TreeBuilder::keepRunningUntilFailure(std::string name) {
  return node(NodeKind::KeepRunningUntilFailure, std::move(name));
}
TreeBuilder& TreeBuilder::timeout(std::string name, Duration limit) {
  open(NodeKind::Timeout, std::move(name)).duration = limit;
  return *this;
}
TreeBuilder& TreeBuilder::delay(std::string name, Duration wait) {
  open(NodeKind::Delay, std::move(name)).duration = wait;
  return *this;
}
TreeBuilder& TreeBuilder::runOnce(std::string name, bool then_skip) {
  open(NodeKind::RunOnce, std::move(name)).flag = then_skip;
  return *this;
}
TreeBuilder& TreeBuilder::rateController(std::string name, Duration period) {
  open(NodeKind::RateController, std::move(name)).duration = period;
  return *this;
}
TreeBuilder& TreeBuilder::alwaysSuccess(std::string name) {
  return node(NodeKind::AlwaysSuccess, std::move(name));
}
TreeBuilder& TreeBuilder::alwaysFailure(std::string name) {
  return node(NodeKind::AlwaysFailure, std::move(name));
}
TreeBuilder& TreeBuilder::sleep(std::string name, Duration duration) {
  open(NodeKind::Sleep, std::move(name)).duration = duration;
  closeFinishedDecorators();
  return *this;
}

TreeBuilder& TreeBuilder::script(std::string name, std::string_view assembly, std::string source) {
  Expression e = assembleExpression(assembly, spec_.blackboard);
  e.source = std::move(source);
  open(NodeKind::Script, std::move(name)).expression =
      static_cast<std::int32_t>(spec_.expressions.size());
  spec_.expressions.push_back(std::move(e));
  closeFinishedDecorators();
  return *this;
}

TreeBuilder& TreeBuilder::condition(std::string name, std::string_view assembly,
                                    std::string source) {
  Expression e = assembleExpression(assembly, spec_.blackboard);
  e.source = std::move(source);
  open(NodeKind::Condition, std::move(name)).expression =
      static_cast<std::int32_t>(spec_.expressions.size());
  spec_.expressions.push_back(std::move(e));
  closeFinishedDecorators();
  return *this;
}

TreeBuilder& TreeBuilder::user(std::string name, std::string type,
                               const std::vector<std::pair<std::string, std::string>>& bindings) {
  std::vector<PortBinding> ports;
  for (const auto& [port, text] : bindings) {
    PortBinding b{port, -1, {}};
    if (text.starts_with('$')) {
      b.slot = spec_.blackboard.find(std::string_view(text).substr(1));
      if (b.slot < 0) {
        throw SpecError(fmt::format("node '{}' port '{}': no slot '{}'", name, port, text));
      }
    } else {
      detail::Scanner sc(text);
      b.constant = sc.literal();
      if (!sc.atEnd()) {
        throw SpecError(
            fmt::format("node '{}' port '{}': '{}' is not a literal", name, port, text));
      }
    }
    ports.push_back(std::move(b));
  }
  NodeSpec& n = open(NodeKind::UserNode, std::move(name));
  n.mutableDetails().user_type = std::move(type);
  n.mutableDetails().ports = std::move(ports);
  closeFinishedDecorators();
  return *this;
}

std::int32_t TreeBuilder::channelIndex(std::string_view name) const {
  for (std::size_t i = 0; i < spec_.channels.size(); ++i) {
    if (spec_.channels[i].name == name) return static_cast<std::int32_t>(i);
  }
  throw SpecError(fmt::format("no channel named '{}'", name));
}

TreeBuilder& TreeBuilder::actionClient(std::string name, std::string_view channel) {
  const std::int32_t index = channelIndex(channel);
  open(NodeKind::ActionClient, std::move(name)).channel = index;
  closeFinishedDecorators();
  return *this;
}

TreeBuilder& TreeBuilder::serverRoot(std::string name, std::string_view channel) {
  const std::int32_t index = channelIndex(channel);
  open(NodeKind::ServerRoot, std::move(name)).channel = index;
  return *this;
}

TreeBuilder& TreeBuilder::forEach(std::string name, std::string robot_type) {
  open(NodeKind::ForEach, std::move(name)).mutableDetails().user_type = std::move(robot_type);
  return *this;
}

TreeSpec TreeBuilder::build() {
  while (!open_.empty()) end();
  detail::SealAccess::validateAndSeal(spec_);
  return spec_;
}

}  // namespace canopy::format
