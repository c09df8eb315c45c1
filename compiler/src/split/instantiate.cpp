#include "canopy/compiler/split/instantiate.h"

#include <map>

namespace canopy::split {

namespace {

using namespace canopy::ast;

class Builder {
 public:
  Builder(const Program& program, SplitProgram& out) : program_(program), out_(out) {}

  void run() {
    for (const Symbol& s : program_.symbols) {
      if (s.kind == SymbolKind::Param) param_symbols_[s.port] = &s;
    }
    addHosts();
    out_.instances.push_back(Instance{});  // 0: the planner's globals
    std::uint32_t main_instance = newInstance(program_.main_tree, kPlannerHost, 0);
    out_.instantiated = blockNode(*program_.main_tree->body, main_instance);
    out_.recoveries.resize(out_.hosts.size());
    for (HostId h = 1; h < out_.hosts.size(); ++h) addRecovery(h);
    std::uint32_t next = 0;
    auto number = [&next](Node& n) { n.id = next++; };
    forEachNode(*out_.instantiated, number);
    for (NodePtr& r : out_.recoveries) {
      if (r) forEachNode(*r, number);
    }
    out_.node_count = next;
  }

 private:
  void addHosts() {
    Host planner{HostKind::Planner,
                 program_.planner ? program_.planner->name : "planner",
                 {},
                 program_.planner,
                 program_.planner_settings.tick_nanoseconds};
    out_.hosts.push_back(planner);
    for (const Symbol* r : program_.robots) {
      robot_hosts_[r] = static_cast<HostId>(out_.hosts.size());
      out_.hosts.push_back(Host{HostKind::Robot, r->name, r->robot_type, r, tickOfRobot(*r)});
    }
  }

  /// A named robot's own `tick`, else its type's.
  std::int64_t tickOfRobot(const Symbol& robot) const {
    auto it = program_.robot_settings.find(robot.name);
    if (it != program_.robot_settings.end() && it->second.tick_nanoseconds > 0) {
      return it->second.tick_nanoseconds;
    }
    return tickOf(robot.robot_type);
  }

  std::int64_t tickOf(const std::string& robot_type) const {
    auto it = program_.robot_types.find(robot_type);
    return it == program_.robot_types.end() ? 0 : it->second.settings.tick_nanoseconds;
  }

  void addRecovery(HostId h) {
    auto it = program_.robot_types.find(out_.hosts[h].robot_type);
    if (it == program_.robot_types.end() || !it->second.recovery) return;
    const Symbol* tree = it->second.recovery;
    const auto& decl = tree->decl->as<TreeDecl>();
    auto node = std::make_unique<Node>(IrNodeKind::Subtree, decl.range);
    node->doc = decl.doc;
    node->name = decl.name.name;
    node->target = tree;
    node->instance = 0;
    node->robot = h;
    node->body_instance = newInstance(&decl, h, 0);
    node->children.push_back(blockNode(*decl.body, node->body_instance));
    out_.recoveries[h] = std::move(node);
  }

  std::uint32_t newInstance(const TreeDecl* tree, HostId host, std::uint32_t parent) {
    out_.instances.push_back(Instance{tree, host, parent, {}});
    return static_cast<std::uint32_t>(out_.instances.size() - 1);
  }

  /// The host a robot-valued symbol stands for in `instance`.
  HostId robotHost(const Symbol* s, std::uint32_t instance) {
    if (!s) return kNoHost;
    switch (s->kind) {
      case SymbolKind::Robot:
        return robot_hosts_.at(s);
      case SymbolKind::LoopRobot:
        return loopHost(s);
      case SymbolKind::Param: {
        auto it = robot_params_.find({instance, s});
        return it == robot_params_.end() ? kNoHost : it->second;
      }
      default:
        return kNoHost;
    }
  }

  HostId loopHost(const Symbol* loop_var) {
    auto it = loop_hosts_.find(loop_var);
    if (it != loop_hosts_.end()) return it->second;
    const std::string& type = loop_var->type.name;
    HostId h = static_cast<HostId>(out_.hosts.size());
    out_.hosts.push_back(Host{HostKind::EachRobot, "each_" + type, type, loop_var, tickOf(type)});
    loop_hosts_[loop_var] = h;
    return h;
  }

  static std::vector<const Stmt*> nodeStmts(const Block& b) {
    std::vector<const Stmt*> out;
    for (const StmtPtr& s : b.stmts) {
      if (s->kind != StmtKind::LocalVar) out.push_back(s.get());
    }
    return out;
  }

  void declareLocals(const Block& b, std::uint32_t instance) {
    for (const StmtPtr& s : b.stmts) {
      if (s->kind == StmtKind::LocalVar) {
        out_.instances[instance].locals.push_back(&s->as<LocalVarStmt>());
      }
    }
  }

  /// A block is a sequence of its nodes, or just the node when there is one.
  NodePtr blockNode(const Block& b, std::uint32_t instance) {
    declareLocals(b, instance);
    std::vector<const Stmt*> stmts = nodeStmts(b);
    if (stmts.size() == 1) return stmtNode(*stmts[0], instance);
    auto n = std::make_unique<Node>(IrNodeKind::Composite, b.range);
    n->doc = b.doc;
    n->instance = instance;
    for (const Stmt* s : stmts) n->children.push_back(stmtNode(*s, instance));
    return n;
  }

  NodePtr bodyNode(const Stmt& s, std::uint32_t instance) {
    return s.kind == StmtKind::Block ? blockNode(s.as<Block>(), instance) : stmtNode(s, instance);
  }

  NodePtr stmtNode(const Stmt& s, std::uint32_t instance) {
    NodePtr n = makeStmtNode(s, instance);
    if (n->doc.empty()) n->doc = s.doc;
    return n;
  }

  NodePtr makeStmtNode(const Stmt& s, std::uint32_t instance) {
    switch (s.kind) {
      case StmtKind::Block:
        return blockNode(s.as<Block>(), instance);
      case StmtKind::LocalVar: {
        // Only a decorator's unbraced body can be a declaration: it declares
        // and ticks nothing, an empty sequence.
        out_.instances[instance].locals.push_back(&s.as<LocalVarStmt>());
        return node(IrNodeKind::Composite, s, instance);
      }
      case StmtKind::Composite: {
        auto& c = s.as<CompositeStmt>();
        auto n = node(IrNodeKind::Composite, s, instance);
        n->composite = c.composite;
        n->args = controlArgs(c.args);
        declareLocals(*c.body, instance);
        for (const Stmt* child : nodeStmts(*c.body)) {
          n->children.push_back(stmtNode(*child, instance));
        }
        return n;
      }
      case StmtKind::Decorator: {
        auto& d = s.as<DecoratorStmt>();
        auto n = node(IrNodeKind::Decorator, s, instance);
        n->decorator = d.decorator;
        n->args = controlArgs(d.args);
        n->children.push_back(bodyNode(*d.body, instance));
        return n;
      }
      case StmtKind::If: {
        auto& i = s.as<IfStmt>();
        auto n = node(IrNodeKind::IfThenElse, s, instance);
        n->children.push_back(conditionNode(*i.cond, instance));
        n->children.push_back(blockNode(*i.then, instance));
        if (i.otherwise) n->children.push_back(bodyNode(*i.otherwise, instance));
        return n;
      }
      case StmtKind::While: {
        auto& w = s.as<WhileStmt>();
        auto n = node(IrNodeKind::WhileDoElse, s, instance);
        n->children.push_back(conditionNode(*w.cond, instance));
        n->children.push_back(blockNode(*w.body, instance));
        if (w.otherwise) n->children.push_back(blockNode(*w.otherwise, instance));
        return n;
      }
      case StmtKind::ForEach: {
        auto& f = s.as<ForEachStmt>();
        auto n = node(IrNodeKind::ForEach, s, instance);
        n->name = f.var.name;
        n->robot = loopHost(f.symbol);
        n->children.push_back(blockNode(*f.body, instance));
        return n;
      }
      case StmtKind::Check: {
        auto n = node(IrNodeKind::Check, s, instance);
        n->expr = s.as<CheckStmt>().cond.get();
        return n;
      }
      case StmtKind::Call: {
        NodePtr n = callNode(s.as<CallStmt>().call->as<CallExpr>(), instance);
        n->range = s.range;
        return n;
      }
      case StmtKind::Assign: {
        auto& a = s.as<AssignStmt>();
        auto n = node(IrNodeKind::Assign, s, instance);
        n->assign_target = a.target.get();
        n->expr = a.value.get();
        return n;
      }
    }
    return node(IrNodeKind::Check, s, instance);
  }

  static NodePtr node(IrNodeKind k, const Stmt& s, std::uint32_t instance) {
    auto n = std::make_unique<Node>(k, s.range);
    n->instance = instance;
    return n;
  }

  static std::vector<PortBinding> controlArgs(const std::vector<Arg>& args) {
    std::vector<PortBinding> out;
    for (const Arg& a : args) {
      out.push_back(
          PortBinding{a.name ? a.name->name : std::string(), false, a.value->type, a.value.get()});
    }
    return out;
  }

  /// An `if`/`while` condition: a call decides by its status, a boolean
  /// expression by a check.
  NodePtr conditionNode(const Expr& cond, std::uint32_t instance) {
    if (cond.kind == ExprKind::Call && cond.as<CallExpr>().target) {
      return callNode(cond.as<CallExpr>(), instance);
    }
    // `if !Cond()`: the call's status, inverted.
    if (cond.kind == ExprKind::Unary) {
      const auto& u = cond.as<UnaryExpr>();
      if (u.op == UnaryOp::Not && u.operand->kind == ExprKind::Call &&
          u.operand->as<CallExpr>().target) {
        auto inverter = std::make_unique<Node>(IrNodeKind::Decorator, cond.range);
        inverter->instance = instance;
        inverter->decorator = ast::DecoratorKind::Invert;
        inverter->children.push_back(callNode(u.operand->as<CallExpr>(), instance));
        return inverter;
      }
    }
    auto n = std::make_unique<Node>(IrNodeKind::Check, cond.range);
    n->instance = instance;
    n->expr = &cond;
    return n;
  }

  NodePtr callNode(const CallExpr& c, std::uint32_t instance) {
    const Symbol& target = *c.target;
    HostId robot = robotHost(c.robot, instance);
    if (target.kind == SymbolKind::Tree) return treeCall(c, instance, robot);
    const auto& decl = target.decl->as<ActionDecl>();
    auto n = std::make_unique<Node>(
        target.kind == SymbolKind::Condition ? IrNodeKind::Condition : IrNodeKind::Action, c.range);
    n->instance = instance;
    n->name = target.name;
    n->target = &target;
    n->robot = robot;
    n->args = portArgs(c.args, decl.ports);
    return n;
  }

  static std::vector<PortBinding> portArgs(const std::vector<Arg>& args,
                                           const std::vector<Port>& ports) {
    std::vector<PortBinding> out;
    for (const Arg& a : args) {
      if (a.port < 0 || static_cast<std::size_t>(a.port) >= ports.size()) continue;
      const Port& p = ports[static_cast<std::size_t>(a.port)];
      out.push_back(PortBinding{p.name.name, p.dir == PortDir::Out, a.value->type, a.value.get()});
    }
    return out;
  }

  NodePtr treeCall(const CallExpr& c, std::uint32_t instance, HostId robot) {
    const auto& decl = c.target->decl->as<TreeDecl>();
    bool robot_tree = decl.placement.kind == PlacementKind::AnyRobot ||
                      decl.placement.kind == PlacementKind::RobotType;
    // A robot tree called from a robot tree runs on the caller's robot.
    HostId host =
        robot_tree ? (robot != kNoHost ? robot : out_.instances[instance].host) : kPlannerHost;
    auto n = std::make_unique<Node>(IrNodeKind::Subtree, c.range);
    n->instance = instance;
    n->name = decl.name.name;
    n->target = c.target;
    n->robot = robot;
    n->args = portArgs(c.args, decl.params);
    n->body_instance = newInstance(&decl, host, instance);
    for (const Arg& a : c.args) {
      if (a.port < 0 || a.value->kind != ExprKind::Name) continue;
      const Port& p = decl.params[static_cast<std::size_t>(a.port)];
      if (p.type.array_depth != 0) continue;
      HostId bound = robotHost(a.value->as<NameExpr>().symbol, instance);
      if (bound == kNoHost) continue;
      if (auto it = param_symbols_.find(&p); it != param_symbols_.end()) {
        robot_params_[{n->body_instance, it->second}] = bound;
      }
    }
    n->children.push_back(blockNode(*decl.body, n->body_instance));
    return n;
  }

  const Program& program_;
  SplitProgram& out_;
  std::map<const Symbol*, HostId> robot_hosts_;
  std::map<const Symbol*, HostId> loop_hosts_;
  std::map<const Port*, const Symbol*> param_symbols_;
  std::map<std::pair<std::uint32_t, const Symbol*>, HostId> robot_params_;
};

}  // namespace

void Instantiate::run(SplitProgram& out) {
  Builder(program_, out).run();
}

}  // namespace canopy::split
