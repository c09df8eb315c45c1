#pragma once
/// The split IR: the program after instantiation, one behavior tree per host
/// joined by channels. Built by Instantiate (one tree rooted at the planner's
/// `main`), annotated by HostAssignment, cut by SplitPass into per-host trees.
/// It is plain data: a bundle emitter or the BehaviorTree.CPP exporter walks
/// `SplitProgram::trees` and `SplitProgram::channels` and needs nothing else.
///
/// Expressions are not copied: leaves point at the checked AST expressions,
/// which stay alive with the Compilation. Robot parameters, being compile-time,
/// are resolved into `Node::robot`/`Node::instance` rather than rewritten.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "canopy/compiler/sema/sema.h"
#include "canopy/compiler/syntax/ast.h"

namespace canopy::split {

enum class HostKind : std::uint8_t {
  Planner,    ///< the task planning unit
  Robot,      ///< one named robot of the fleet
  EachRobot,  ///< every robot of a type bound by `for each` (topics under `~/`)
};

struct Host {
  HostKind kind;
  std::string name;                   ///< planner or robot name; EachRobot: `each_<Type>`
  std::string robot_type;             ///< Robot, EachRobot
  const Symbol* symbol = nullptr;     ///< planner, robot, or the `for each` variable
  std::int64_t tick_nanoseconds = 0;  ///< 0: the runtime's default
};
using HostId = std::uint32_t;
inline constexpr HostId kPlannerHost = 0;
inline constexpr HostId kNoHost = UINT32_MAX;

enum class IrNodeKind : std::uint8_t {
  Composite,     ///< `composite`, children in order
  Decorator,     ///< `decorator`, one child
  IfThenElse,    ///< children: condition, then, else (optional)
  WhileDoElse,   ///< children: condition, body, else (optional)
  ForEach,       ///< one child instantiated per live robot of `loop`'s type
  Subtree,       ///< an instantiated tree call, one child: its body
  Action,        ///< leaf: an action call
  Condition,     ///< leaf: a condition call
  Check,         ///< leaf: `check expr`
  Assign,        ///< leaf: `target = value` (SetBlackboard)
  ActionClient,  ///< leaf: sends `channel`'s command, reports its status (Algorithm 1)
  ActionServer,  ///< one child: runs it for `channel`'s command (Algorithm 2)
  ServerSet,     ///< a robot's servers when it serves several channels
};

/// One argument of a call or control node, bound to its port.
struct PortBinding {
  std::string port;
  bool output = false;
  Type type;
  const ast::Expr* value = nullptr;
};

/// A tree instance: the scope its parameters and local variables live in.
/// Instance 0 is the planner's global blackboard.
struct Instance {
  const ast::TreeDecl* tree = nullptr;  ///< null for instance 0
  HostId host = kPlannerHost;           ///< where the tree's own nodes run
  std::uint32_t parent = 0;
  std::vector<const ast::LocalVarStmt*> locals;  ///< declared (and initialised) on entry
};

struct Node {
  IrNodeKind kind;
  std::uint32_t id =
      0;  ///< preorder number in the instantiated tree (HostAssignment indexes by it)
  SourceRange range;
  std::string doc;
  std::uint32_t instance = 0;  ///< the tree instance whose blackboard the node reads

  ast::CompositeKind composite = ast::CompositeKind::Sequence;
  ast::DecoratorKind decorator = ast::DecoratorKind::Repeat;
  std::string name;                 ///< called action/condition/tree; ForEach: the variable
  const Symbol* target = nullptr;   ///< Action, Condition, Subtree
  HostId robot = kNoHost;           ///< the host named before the dot, if any
  std::vector<PortBinding> args;    ///< call ports, control-node arguments
  const ast::Expr* expr = nullptr;  ///< Check: the condition; Assign: the value
  const ast::Expr* assign_target = nullptr;  ///< Assign
  std::uint32_t body_instance = 0;           ///< Subtree: the instance its body runs in
  int channel = -1;                          ///< ActionClient, ActionServer
  /// The root of a server subtree that is a call: its ports are bound to
  /// this channel's command (inputs) and state (outputs) fields of the same
  /// name instead of to `args[].value`, which the client evaluates.
  int ports_from_channel = -1;
  std::vector<std::unique_ptr<Node>> children;

  Node(IrNodeKind k, SourceRange r) : kind(k), range(r) {}
};
using NodePtr = std::unique_ptr<Node>;

/// One blackboard value a server subtree exchanges with its client.
struct Field {
  std::string name;
  Type type;
  const ast::Expr* source = nullptr;  ///< the caller's expression or variable
  std::uint32_t instance = 0;         ///< the caller's instance, for printing `source`
};

/// A split point: the action variable a_i = {c_i, x_i, r_i} on the client
/// and its dual a_i^d on the server (Definitions 2-4).
struct Channel {
  std::uint32_t index = 0;  ///< i
  HostId client = kPlannerHost;
  HostId server = kPlannerHost;
  std::string name;          ///< the topic token: `navigate`, `navigate_2`
  std::string channel_name;  ///< `/r1/navigate`, `~/navigate`: topicPrefix
  std::string command_topic, state_topic, status_topic;  ///< format::channelTopics(channelName)
  std::vector<Field> command;                            ///< c_i: values the server reads
  std::vector<Field> state;  ///< x_i: values the server writes, copied to the caller
  SourceRange range;         ///< the subtree that was cut out
  std::string label;         ///< what was cut out: `Navigate`, `sequence`
};

struct HostTree {
  HostId host = kPlannerHost;
  NodePtr root;  ///< null for a robot that serves no channel
};

struct SplitProgram {
  std::vector<Host> hosts;  ///< the planner first, then robots in fleet order
  std::vector<Instance> instances;
  NodePtr instantiated;  ///< Instantiate's output; SplitPass moves it into `trees`
  /// Per host: its robot type's `recovery` tree instantiated on it, or null.
  /// SplitPass moves them under the robots' roots (eq. 3).
  std::vector<NodePtr> recoveries;
  std::uint32_t node_count = 0;  ///< ids of instantiated nodes are below this
  std::vector<HostTree> trees;   ///< one per host, in `hosts` order
  std::vector<Channel> channels;
  std::string file;  ///< the root file's path as given, for printing
};

/// `ComputePathToPose` → `compute_path_to_pose`: the paper's topic style.
std::string topicToken(const std::string& name);
/// The name of the channel `token` served by `host` (canopy/format/channel_names.h):
/// `navigate` on host `r1` → `/r1/navigate`; EachRobot hosts → `~/navigate`.
std::string topicPrefix(const Host& host, const std::string& token);

/// The source text of an expression, with minimal parentheses.
std::string exprText(const ast::Expr& e);

const char* irNodeKindName(IrNodeKind k);
/// The paper's name of a control node: `Sequence`, `ReactiveFallback`, `Repeat`.
std::string paperName(ast::CompositeKind k);
std::string paperName(ast::DecoratorKind k);

/// Preorder walk.
template <typename F>
void forEachNode(const Node& n, F&& f) {
  f(n);
  for (const NodePtr& c : n.children) forEachNode(*c, f);
}
template <typename F>
void forEachNode(Node& n, F&& f) {
  f(n);
  for (NodePtr& c : n.children) forEachNode(*c, f);
}

}  // namespace canopy::split
