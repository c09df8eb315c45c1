#pragma once

/// The executable description of ONE host's behavior tree: what the compiler emits, what the
/// bundle stores and what the engine instantiates. Plain data, versioned (kTreeSpecVersion).
///
/// Layout rules (checked by validateTree, relied on by the engine):
///   - nodes are in pre-order; nodes[0] is the root;
///   - NodeSpec::end is one past the node's last descendant, so the children of node i are
///     c = i+1, then c = nodes[c].end, ... while c < nodes[i].end;
///   - a node's stable path for traces is the names of its ancestors and itself joined by '/';
///     sibling names are unique, names contain no '/', blanks or control characters (nor do
///     slot and channel names and types);
///   - slot, expression and channel references are indices into the vectors of the same TreeSpec;
///   - sources and origins are both empty, or origins has one entry per node and each names a
///     file of `sources`.

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "canopy/format/expression.h"
#include "canopy/format/node_kind.h"
#include "canopy/format/value.h"

namespace canopy::format {

/// 2: node origins (TreeSpec::sources, TreeSpec::origins).
inline constexpr std::uint32_t kTreeSpecVersion = 2;

/// One typed blackboard entry.
struct SlotSpec {
  std::string name;  ///< Unique within the blackboard; used only when loading.
  ValueType type;
  std::string opaque_type;    ///< For BaseType::Opaque: the user type's name (e.g. "Path").
  Value initial;              ///< Empty: the type's zero value (opaque slots are always empty).
  bool is_parameter = false;  ///< A tree parameter: TreeOptions::parameters may override it.
  friend bool operator==(const SlotSpec&, const SlotSpec&) = default;
};

struct BlackboardSpec {
  std::vector<SlotSpec> slots;

  /// Index of the slot named `name`, or -1. Linear: for building and loading, not ticking.
  std::int32_t find(std::string_view name) const;
  friend bool operator==(const BlackboardSpec&, const BlackboardSpec&) = default;
};

/// How one port of a user node is connected: to a blackboard slot, or to a constant.
struct PortBinding {
  std::string port;
  std::int32_t slot = -1;  ///< -1: the constant below is used.
  Value constant;
  friend bool operator==(const PortBinding&, const PortBinding&) = default;
};

/// What few nodes carry: a doc comment, a user node's type and port bindings, a ForEach's
/// robot type. Kept out of line (NodeSpec::details) so that the common node stays small.
struct NodeDetails {
  std::string doc;        ///< Free text from the source (a doc comment), may be empty.
  std::string user_type;  ///< UserNode: the registered node type name; ForEach: the robot type.
  std::vector<PortBinding> ports;  ///< UserNode: port bindings, any order.
  friend bool operator==(const NodeDetails&, const NodeDetails&) = default;
};

/// One node. 80 bytes, no padding: a tree file of 10,000 nodes is read into 0.8 MB of these,
/// and every pass of loading it (parse, validate, fingerprint, instantiate) streams through
/// them, so the fields every node has are inline and the rest (NodeDetails) are boxed. A node
/// copies, moves and compares like plain data; absent details read as empty ones.
struct NodeSpec {
  NodeKind kind = NodeKind::AlwaysSuccess;
  bool flag = false;      ///< A kind parameter, with count, count2 and duration below.
  std::uint32_t end = 0;  ///< One past the last descendant (pre-order).
  std::string name;       ///< Path segment; see the layout rules above.
  /// Kind parameters; which ones a kind reads and their spelling is in kindInfo(kind).params.
  std::int64_t count = 0;
  std::int64_t count2 = 0;
  Duration duration{0};
  std::int32_t expression = -1;  ///< Script / Condition: index into TreeSpec::expressions.
  std::int32_t channel = -1;     ///< ActionClient / ServerRoot: index into TreeSpec::channels.

  const std::string& doc() const { return details().doc; }
  const std::string& userType() const { return details().user_type; }
  const std::vector<PortBinding>& ports() const { return details().ports; }
  const NodeDetails& details() const { return details_ ? *details_ : kNoDetails; }
  /// The node's details for writing, created on first use.
  NodeDetails& mutableDetails();

  NodeSpec() = default;
  NodeSpec(const NodeSpec& other);
  NodeSpec& operator=(const NodeSpec& other);
  NodeSpec(NodeSpec&&) noexcept = default;
  NodeSpec& operator=(NodeSpec&&) noexcept = default;
  ~NodeSpec() = default;
  friend bool operator==(const NodeSpec& a, const NodeSpec& b);

 private:
  static const NodeDetails kNoDetails;
  std::unique_ptr<NodeDetails> details_;  ///< Null: no doc, no type, no ports.
};

enum class ChannelRole : std::uint8_t { Client, Server };

/// Where a node comes from: a line and column (from 1) of TreeSpec::sources[file]. Line 0: no
/// position (a tree built by hand). A node the compiler made for a statement (the argument
/// script of a call, a server's wrapper) has the position of that statement. Kept beside the
/// nodes (TreeSpec::origins), not in them: only tools read them, never the engine.
struct NodeOrigin {
  std::uint32_t file = 0;
  std::uint32_t line = 0;
  std::uint32_t column = 0;
  friend bool operator==(const NodeOrigin&, const NodeOrigin&) = default;
};

struct TreeSpec;
namespace detail {
struct SealAccess;
}

/// What readTree (and TreeBuilder::build) proved about a spec, so that Tree does not prove it
/// again: validateTree accepted it, and each expression's maximum stack depth. The seal holds a
/// fingerprint of every field the engine's memory safety rests on (kinds, subtree ends, every
/// index, slot and value types, the bytecode), so a spec changed after it was read, or a seal
/// copied onto another spec, is checked again in full; a spec assembled by hand has no seal
/// and is always checked. Names, docs, expression sources and node origins are not covered (the
/// engine never indexes with them).
/// Only the runtime's own reader and builder mint seals. A seal is not part of a spec's value:
/// specs compare equal whatever their seals.
class SpecSeal {
 public:
  /// Whether `spec` still has the fingerprint this seal was made for.
  bool covers(const TreeSpec& spec) const;
  /// Expression i's verified maximum stack depth in cells, or -1: verify it again (code with
  /// a `pop`, whose operand widths only the verifier knows).
  std::int32_t depth(std::size_t expression) const {
    return expression < depths_.size() ? depths_[expression] : -1;
  }
  friend bool operator==(const SpecSeal&, const SpecSeal&) { return true; }

 private:
  friend struct detail::SealAccess;
  bool valid_ = false;
  std::uint64_t fingerprint_ = 0;
  std::vector<std::int32_t> depths_;
};

/// A remote action endpoint of this host. The command slots travel client -> server with each
/// goal; the state slots travel server -> client with each reply (the paper's c and x).
struct ChannelSpec {
  std::string name;  ///< Matches the peer's channel name, e.g. "/robot1/navigate".
  ChannelRole role = ChannelRole::Client;
  std::vector<std::int32_t> command_slots;
  std::vector<std::int32_t> state_slots;
  friend bool operator==(const ChannelSpec&, const ChannelSpec&) = default;
};

struct TreeSpec {
  std::uint32_t version = kTreeSpecVersion;
  std::string host;  ///< The host this tree runs on ("planner", "robot1", ...).
  Duration tick_period{100'000'000};
  BlackboardSpec blackboard;
  std::vector<NodeSpec> nodes;  ///< Pre-order; nodes[0] is the root.
  std::vector<Expression> expressions;
  std::vector<ChannelSpec> channels;
  /// The source files `origins` point into, named as the bundle manifest's `sources` name them
  /// (`patrol.task`, `std/nav.task`).
  std::vector<std::string> sources;
  std::vector<NodeOrigin> origins;  ///< Empty, or origins[i] is nodes[i]'s.
  SpecSeal seal;                    ///< Set by readTree and TreeBuilder::build; see SpecSeal.
  friend bool operator==(const TreeSpec&, const TreeSpec&) = default;
};

/// Checks every layout rule, child counts per kind, slot/expression/channel references and
/// expression bytecode (see verifyExpression). Throws SpecError naming the node.
void validateTree(const TreeSpec& spec);

struct SpecError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Builds a TreeSpec in pre-order with nesting calls. Composites are closed with end();
/// decorators close themselves after their one child. Example:
///
///   TreeBuilder b("robot1");
///   b.slot("battery", 0.8).slot("docked", false);
///   b.reactiveSequence("root")
///       .condition("ok", "load battery; push.f 0.2; gt.f")
///       .user("move", "MoveTo", {{"goal", "$goal"}})
///    .end();
///   TreeSpec spec = b.build();
///
/// Expressions are written in the assembly text of expression.h; slot names resolve against
/// the slots declared so far. Errors throw SpecError.
class TreeBuilder {
 public:
  explicit TreeBuilder(std::string host = "host");

  TreeBuilder& tickPeriod(Duration period);
  /// Declares a slot with its type taken from the initial value.
  TreeBuilder& slot(std::string name, Value initial);
  TreeBuilder& slot(std::string name, ValueType type, Value initial = {});
  TreeBuilder& opaqueSlot(std::string name, std::string opaque_type);
  TreeBuilder& parameter(std::string name, Value initial);
  TreeBuilder& channel(std::string name, ChannelRole role,
                       const std::vector<std::string>& command_slots,
                       const std::vector<std::string>& state_slots);

  /// Generic form: any kind, parameters set afterwards with the setters below.
  TreeBuilder& node(NodeKind kind, std::string name);
  TreeBuilder& doc(std::string text);  ///< Applies to the node opened last.
  TreeBuilder& end();                  ///< Closes the innermost open composite.

  TreeBuilder& sequence(std::string name) { return node(NodeKind::Sequence, std::move(name)); }
  TreeBuilder& sequenceWithMemory(std::string name);
  TreeBuilder& reactiveSequence(std::string name);
  TreeBuilder& fallback(std::string name) { return node(NodeKind::Fallback, std::move(name)); }
  TreeBuilder& reactiveFallback(std::string name);
  TreeBuilder& parallel(std::string name, std::int64_t success_threshold,
                        std::int64_t failure_threshold);
  TreeBuilder& parallelAll(std::string name, std::int64_t max_failures);
  TreeBuilder& ifThenElse(std::string name);
  TreeBuilder& whileDoElse(std::string name);
  TreeBuilder& recovery(std::string name, std::int64_t number_of_retries);
  TreeBuilder& pipelineSequence(std::string name);
  TreeBuilder& roundRobin(std::string name);
  TreeBuilder& inverter(std::string name);
  TreeBuilder& forceSuccess(std::string name);
  TreeBuilder& forceFailure(std::string name);
  TreeBuilder& repeat(std::string name, std::int64_t cycles);   ///< -1: forever.
  TreeBuilder& retry(std::string name, std::int64_t attempts);  ///< -1: forever.
  TreeBuilder& keepRunningUntilFailure(std::string name);
  TreeBuilder& timeout(std::string name, Duration limit);
  TreeBuilder& delay(std::string name, Duration wait);
  TreeBuilder& runOnce(std::string name, bool then_skip = true);
  TreeBuilder& rateController(std::string name, Duration period);
  TreeBuilder& alwaysSuccess(std::string name);
  TreeBuilder& alwaysFailure(std::string name);
  TreeBuilder& sleep(std::string name, Duration duration);
  /// `source` is the `.task` text the expression came from, quoted in runtime diagnostics.
  TreeBuilder& script(std::string name, std::string_view assembly, std::string source = {});
  TreeBuilder& condition(std::string name, std::string_view assembly, std::string source = {});
  /// A user node. Each binding is {port, text}: "$slot" binds a slot, anything else is parsed
  /// as a literal in tree-format syntax (42, 0.5, true, "text", 100ms, (1,2,0), [1,2]).
  TreeBuilder& user(std::string name, std::string type,
                    const std::vector<std::pair<std::string, std::string>>& bindings = {});
  TreeBuilder& actionClient(std::string name, std::string_view channel);
  TreeBuilder& serverRoot(std::string name, std::string_view channel);
  /// `for each` over the live robots of `robot_type`: its one child is the body, closed with
  /// end(). Channels the body uses are named with `~` (`~/go_to`), one endpoint per robot.
  TreeBuilder& forEach(std::string name, std::string robot_type);

  /// Closes what is still open, validates and returns the spec.
  TreeSpec build();

  const BlackboardSpec& blackboard() const { return spec_.blackboard; }

 private:
  NodeSpec& open(NodeKind kind, std::string name);
  void closeNode();
  void closeFinishedDecorators();
  std::int32_t channelIndex(std::string_view name) const;

  TreeSpec spec_;
  std::vector<std::uint32_t> open_;  ///< Indices of nodes whose children are being added.
};

}  // namespace canopy::format
