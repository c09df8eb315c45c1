#include "canopy/compiler/sema/sema.h"

#include <algorithm>
#include <functional>
#include <optional>
#include <set>

#include "canopy/compiler/sema/constant_folding.h"

namespace canopy {

const char* describe(SymbolKind kind) {
  switch (kind) {
    case SymbolKind::Const:
      return "constant";
    case SymbolKind::GlobalVar:
      return "planner variable";
    case SymbolKind::LocalVar:
      return "variable";
    case SymbolKind::Param:
      return "parameter";
    case SymbolKind::LoopRobot:
      return "robot variable";
    case SymbolKind::Action:
      return "action";
    case SymbolKind::Condition:
      return "condition";
    case SymbolKind::Tree:
      return "tree";
    case SymbolKind::Planner:
      return "planner";
    case SymbolKind::Robot:
      return "robot";
    case SymbolKind::RobotType:
      return "robot type";
    case SymbolKind::OpaqueType:
      return "type";
    case SymbolKind::Builtin:
      return "function";
  }
  return "name";
}

namespace {

using namespace ast;

/// What a node can return, for the unreachable-node lint.
struct Outcomes {
  bool success = true;
  bool failure = true;
};

/// Where the tree being checked runs.
struct TreeContext {
  const TreeDecl* tree = nullptr;
  bool on_robot = false;
  std::string robot_type;  ///< empty for `on robot` (any type)
};

class Scope {
 public:
  explicit Scope(Scope* parent) : parent_(parent) {}
  Symbol* find(const std::string& name) const {
    for (const Scope* s = this; s; s = s->parent_) {
      auto it = s->names_.find(name);
      if (it != s->names_.end()) return it->second;
    }
    return nullptr;
  }
  Symbol* findHere(const std::string& name) const {
    auto it = names_.find(name);
    return it == names_.end() ? nullptr : it->second;
  }
  void add(Symbol* s) { names_[s->name] = s; }
  void collectNames(std::vector<std::string>& out) const {
    for (const Scope* s = this; s; s = s->parent_) {
      for (auto& [n, _] : s->names_) out.push_back(n);
    }
  }

 private:
  Scope* parent_;
  std::map<std::string, Symbol*> names_;
};

class Analyzer {
 public:
  Analyzer(const std::vector<Module*>& modules, FileId root, DiagnosticEngine& diags)
      : modules_(modules), root_(root), diags_(diags), program_(std::make_unique<Program>()) {}

  std::unique_ptr<Program> run() {
    declareBuiltins();
    for (Module* m : modules_) declareGlobals(*m);
    for (Module* m : modules_) resolveSignatures(*m);
    for (Module* m : modules_) checkFleet(*m);
    checkFleetComplete();
    for (Module* m : modules_) checkConstsAndVars(*m);
    for (Module* m : modules_) checkTrees(*m);
    checkRecursion();
    // Lints are noise next to errors: they run only on a correct program.
    if (!diags_.hasErrors()) lintUnused();
    return std::move(program_);
  }

 private:
  // ------------------------------------------------------------ symbols

  Symbol* newSymbol(SymbolKind kind, std::string name, SourceRange range) {
    Symbol& s = program_->symbols.emplace_back();
    s.kind = kind;
    s.name = std::move(name);
    s.range = range;
    s.module = range.file;
    return &s;
  }

  void declareGlobal(Symbol* s) {
    if (s->name.empty()) return;
    auto [it, fresh] = globals_.emplace(s->name, s);
    if (!fresh) {
      diags_.report(DiagCode::E0101, s->range, "`{}` is already defined", s->name)
          .notes.push_back({it->second->range, fmt::format("the {} `{}` is defined here",
                                                           describe(it->second->kind), s->name)});
      return;
    }
    program_->globals[s->name] = s;
  }

  void declareBuiltins() {
    for (const char* name : {"Pose2D", "len", "abs", "min", "max"}) {
      Symbol* s = newSymbol(SymbolKind::Builtin, name, {});
      globals_[name] = s;
    }
  }

  void declareGlobals(Module& m) {
    for (DeclPtr& d : m.decls) {
      switch (d->kind) {
        case DeclKind::Type: {
          auto& t = d->as<TypeDecl>();
          Symbol* s = newSymbol(SymbolKind::OpaqueType, t.name.name, t.name.range);
          s->decl = d.get();
          s->type = Type::named(TypeKind::Opaque, t.name.name);
          declareGlobal(s);
          break;
        }
        case DeclKind::Const:
        case DeclKind::Var: {
          bool is_const = d->kind == DeclKind::Const;
          VarDecl& v = is_const ? d->as<ConstDecl>().var : d->as<GlobalVarDecl>().var;
          Symbol* s = newSymbol(is_const ? SymbolKind::Const : SymbolKind::GlobalVar, v.name.name,
                                v.name.range);
          s->decl = d.get();
          s->var = &v;
          declareGlobal(s);
          break;
        }
        case DeclKind::Action: {
          auto& a = d->as<ActionDecl>();
          Symbol* s = newSymbol(a.is_condition ? SymbolKind::Condition : SymbolKind::Action,
                                a.name.name, a.name.range);
          s->decl = d.get();
          declareGlobal(s);
          break;
        }
        case DeclKind::Tree: {
          auto& t = d->as<TreeDecl>();
          Symbol* s = newSymbol(SymbolKind::Tree, t.name.name, t.name.range);
          s->decl = d.get();
          declareGlobal(s);
          break;
        }
        case DeclKind::Fleet:
          declareFleet(d->as<FleetDecl>());
          break;
        case DeclKind::Import:
          break;
      }
    }
  }

  void declareFleet(FleetDecl& fleet) {
    if (program_->has_fleet) {
      diags_.report(DiagCode::E0105, fleet.range, "a program has one fleet")
          .notes.push_back({fleet_range_, "the fleet is declared here"});
      return;
    }
    program_->has_fleet = true;
    fleet_range_ = fleet.range;
    for (FleetMember& m : fleet.members) {
      switch (m.kind) {
        case FleetMemberKind::Planner: {
          Symbol* s = newSymbol(SymbolKind::Planner, m.names[0].name, m.names[0].range);
          s->member = &m;
          if (program_->planner) {
            diags_.report(DiagCode::E0105, m.range, "the fleet has one planner")
                .notes.push_back({program_->planner->range, "the planner is declared here"});
            break;
          }
          program_->planner = s;
          declareGlobal(s);
          break;
        }
        case FleetMemberKind::RobotType: {
          Symbol* s = newSymbol(SymbolKind::RobotType, m.names[0].name, m.names[0].range);
          s->member = &m;
          s->type = Type::named(TypeKind::Robot, s->name);
          declareGlobal(s);
          if (globals_[s->name] == s) program_->robot_types[s->name].symbol = s;
          break;
        }
        case FleetMemberKind::Robots:
          for (Ident& n : m.names) {
            Symbol* s = newSymbol(SymbolKind::Robot, n.name, n.range);
            s->member = &m;
            s->robot_type = m.robot_type.name;
            s->type = Type::named(TypeKind::Robot, m.robot_type.name);
            declareGlobal(s);
            if (globals_[s->name] == s) program_->robots.push_back(s);
          }
          break;
        case FleetMemberKind::OpenRobots:
          break;
      }
    }
  }

  /// Records that the file of `at` uses `s`, for the unused-import lint.
  void noteUse(const Symbol* s, const SourceRange& at) {
    if (s && at.file != s->module) module_uses_.insert({at.file, s->module});
  }

  Symbol* lookupGlobal(const std::string& name) const {
    auto it = globals_.find(name);
    return it == globals_.end() ? nullptr : it->second;
  }

  /// Adds "did you mean" to `d` when a candidate of the right kind is close.
  void suggest(Diagnostic& d, const std::string& name, const std::vector<std::string>& candidates) {
    std::string near = closestMatch(name, candidates);
    if (near.empty()) return;
    SourceRange where;
    if (Symbol* s = lookupGlobal(near)) where = s->range;
    d.notes.push_back({where, fmt::format("did you mean `{}`?", near)});
  }

  std::vector<std::string> globalNames(std::initializer_list<SymbolKind> kinds) const {
    std::vector<std::string> out;
    for (auto& [n, s] : globals_) {
      if (kinds.size() == 0 || std::find(kinds.begin(), kinds.end(), s->kind) != kinds.end()) {
        out.push_back(n);
      }
    }
    return out;
  }

  // -------------------------------------------------------------- types

  Type resolveType(const TypeRef& ref) {
    static const std::map<std::string, TypeKind> kBuiltin = {
        {"bool", TypeKind::Bool},         {"int", TypeKind::Int},
        {"float", TypeKind::Float},       {"string", TypeKind::String},
        {"duration", TypeKind::Duration}, {"Pose2D", TypeKind::Pose2D},
        {"robot", TypeKind::Robot},
    };
    Type t;
    if (auto it = kBuiltin.find(ref.name.name); it != kBuiltin.end()) {
      t = Type::of(it->second);
    } else if (Symbol* s = lookupGlobal(ref.name.name);
               s && (s->kind == SymbolKind::OpaqueType || s->kind == SymbolKind::RobotType)) {
      t = s->type;
      ++s->reads;
      noteUse(s, ref.range);
    } else {
      if (ref.name.name.empty()) return Type::error();
      auto& d = diags_.report(DiagCode::E0102, ref.name.range, "unknown type `{}`", ref.name.name);
      std::vector<std::string> names = globalNames({SymbolKind::OpaqueType, SymbolKind::RobotType});
      for (auto& [n, _] : kBuiltin) names.push_back(n);
      suggest(d, ref.name.name, names);
      return Type::error();
    }
    t.array_depth = ref.array_depth;
    return t;
  }

  void resolvePorts(std::vector<Port>& ports) {
    std::map<std::string, const Port*> seen;
    for (Port& p : ports) {
      auto [it, fresh] = seen.emplace(p.name.name, &p);
      if (!fresh) {
        diags_.report(DiagCode::E0101, p.name.range, "port `{}` is declared twice", p.name.name)
            .notes.push_back({it->second->name.range, "first declared here"});
      }
      port_types_[&p] = resolveType(p.type);
    }
  }

  void resolveSignatures(Module& m) {
    for (DeclPtr& d : m.decls) {
      if (d->kind == DeclKind::Action) {
        auto& a = d->as<ActionDecl>();
        resolvePorts(a.ports);
        checkPlacement(a.placement);
      } else if (d->kind == DeclKind::Tree) {
        auto& t = d->as<TreeDecl>();
        resolvePorts(t.params);
        checkPlacement(t.placement);
      }
    }
    // Port defaults are constants: check them once all signatures are known.
    for (DeclPtr& d : m.decls) {
      std::vector<Port>* ports = d->kind == DeclKind::Action ? &d->as<ActionDecl>().ports
                                 : d->kind == DeclKind::Tree ? &d->as<TreeDecl>().params
                                                             : nullptr;
      if (!ports) continue;
      for (Port& p : *ports) {
        if (!p.default_value) continue;
        if (p.dir == PortDir::Out) {
          diags_.report(DiagCode::E0202, p.default_value->range,
                        "output port `{}` cannot have a default value", p.name.name);
          continue;
        }
        Scope empty(nullptr);
        Type got = checkExpr(*p.default_value, empty, port_types_[&p]);
        expectAssignable(got, port_types_[&p], p.default_value->range);
        requireConstant(*p.default_value);
      }
    }
  }

  void checkPlacement(const Placement& p) {
    if (p.kind != PlacementKind::RobotType) return;
    robotTypeNamed(p.robot_type);
  }

  /// The robot type `name` refers to, reporting E0103 if there is none.
  Symbol* robotTypeNamed(const Ident& name) {
    Symbol* s = lookupGlobal(name.name);
    if (s && s->kind == SymbolKind::RobotType) {
      ++s->reads;
      noteUse(s, name.range);
      return s;
    }
    if (name.name.empty()) return nullptr;
    auto& d = diags_.report(DiagCode::E0103, name.range, "unknown robot type `{}`", name.name);
    suggest(d, name.name, globalNames({SymbolKind::RobotType}));
    if (!program_->has_fleet) {
      d.notes.push_back({{}, "robot types are declared in the fleet: `robot type Name;`"});
    }
    return nullptr;
  }

  // -------------------------------------------------------------- fleet

  void checkFleet(Module& m) {
    for (DeclPtr& d : m.decls) {
      if (d->kind != DeclKind::Fleet) continue;
      for (FleetMember& member : d->as<FleetDecl>().members) checkFleetMember(member);
    }
  }

  void checkFleetMember(FleetMember& m) {
    Scope empty(nullptr);
    HostSettings* host = nullptr;
    HostSettings robots_settings;  // a `robot a, b: T { ... }` member's, copied to each robot
    RobotTypeInfo* type_info = nullptr;
    switch (m.kind) {
      case FleetMemberKind::Planner:
        if (program_->planner && program_->planner->member == &m)
          host = &program_->planner_settings;
        break;
      case FleetMemberKind::RobotType: {
        auto it = program_->robot_types.find(m.names[0].name);
        if (it != program_->robot_types.end() && it->second.symbol->member == &m) {
          type_info = &it->second;
          host = &type_info->settings;
        }
        break;
      }
      case FleetMemberKind::Robots:
        robotTypeNamed(m.robot_type);
        host = &robots_settings;
        break;
      case FleetMemberKind::OpenRobots:
        if (Symbol* t = robotTypeNamed(m.robot_type)) program_->robot_types[t->name].open = true;
        break;
    }
    std::set<std::string> seen;
    for (Setting& s : m.settings) {
      if (!seen.insert(s.key.name).second) {
        diags_.report(DiagCode::E0109, s.key.range, "setting `{}` is given twice", s.key.name);
        continue;
      }
      if (s.key.name == "tick") {
        Type got = checkExpr(*s.value, empty, Type::of(TypeKind::Duration));
        expectAssignable(got, Type::of(TypeKind::Duration), s.value->range);
        if (requireConstant(*s.value) && host) {
          std::optional<Constant> tick = foldConstant(*s.value);
          if (tick && tick->kind == Constant::Kind::Duration) {
            host->tick_nanoseconds = tick->integer;
            if (host->tick_nanoseconds <= 0) {
              diags_.report(DiagCode::E0208, s.value->range, "the tick period must be positive");
            }
          }
        }
      } else if (s.key.name == "recovery" && m.kind == FleetMemberKind::RobotType) {
        checkRecoverySetting(s, type_info, m.names[0].name);
      } else {
        bool is_type = m.kind == FleetMemberKind::RobotType;
        auto& d = diags_.report(DiagCode::E0106, s.key.range, "unknown setting `{}`", s.key.name);
        std::vector<std::string> known = {"tick"};
        if (is_type) known.push_back("recovery");
        suggest(d, s.key.name, known);
        d.notes.push_back({{},
                           is_type ? "a robot type has the settings `tick` and `recovery`"
                                   : "the planner and robots have the setting `tick`"});
      }
    }
    if (m.kind == FleetMemberKind::Robots && robots_settings.tick_nanoseconds > 0) {
      for (const Ident& name : m.names) program_->robot_settings[name.name] = robots_settings;
    }
  }

  void checkRecoverySetting(Setting& s, RobotTypeInfo* info, const std::string& robot_type) {
    if (s.value->kind != ExprKind::Name) {
      diags_.report(DiagCode::E0200, s.value->range, "`recovery` names a tree");
      return;
    }
    auto& name = s.value->as<NameExpr>();
    Symbol* tree = lookupGlobal(name.name);
    if (!tree || tree->kind != SymbolKind::Tree) {
      auto& d = diags_.report(DiagCode::E0100, s.value->range, "unknown tree `{}`", name.name);
      suggest(d, name.name, globalNames({SymbolKind::Tree}));
      return;
    }
    name.symbol = tree;
    ++tree->reads;
    auto& decl = tree->decl->as<TreeDecl>();
    if (decl.placement.kind != PlacementKind::AnyRobot &&
        !(decl.placement.kind == PlacementKind::RobotType &&
          decl.placement.robot_type.name == robot_type)) {
      diags_
          .report(DiagCode::E0302, s.value->range,
                  "the recovery tree of `{}` must run on it: declare `tree {}(...) on {}`",
                  robot_type, name.name, robot_type)
          .notes.push_back({tree->range, "the tree is declared here"});
      return;
    }
    for (const Port& p : decl.params) {
      if (!p.default_value && p.dir == PortDir::In) {
        diags_
            .report(DiagCode::E0110, s.value->range,
                    "the recovery tree `{}` needs an argument for `{}`", name.name, p.name.name)
            .notes.push_back({p.range, "the parameter is declared here"});
        return;
      }
    }
    if (info) info->recovery = tree;
  }

  void checkFleetComplete() {
    if (!program_->has_fleet) return;
    if (!program_->planner) {
      diags_.report(DiagCode::E0105, fleet_range_, "the fleet has no planner")
          .notes.push_back({{}, "add one: `planner tpu;`"});
    }
    Symbol* main = lookupGlobal("main");
    if (!main || main->kind != SymbolKind::Tree) {
      diags_.report(DiagCode::E0107, fleet_range_, "the program has no `main` tree")
          .notes.push_back({{}, "the planner runs `tree main() { ... }`"});
      return;
    }
    auto& decl = main->decl->as<TreeDecl>();
    ++main->reads;
    program_->main_tree = &decl;
    if (decl.placement.kind == PlacementKind::AnyRobot ||
        decl.placement.kind == PlacementKind::RobotType) {
      diags_.report(DiagCode::E0107, decl.placement.range, "`main` runs on the planner");
    }
    if (!decl.params.empty()) {
      diags_.report(DiagCode::E0107, decl.params.front().range, "`main` takes no parameters");
    }
  }

  // ---------------------------------------------------- consts and vars

  void checkConstsAndVars(Module& m) {
    for (DeclPtr& d : m.decls) {
      if (d->kind != DeclKind::Const && d->kind != DeclKind::Var) continue;
      bool is_const = d->kind == DeclKind::Const;
      VarDecl& v = is_const ? d->as<ConstDecl>().var : d->as<GlobalVarDecl>().var;
      Symbol* s = lookupGlobal(v.name.name);
      Type t = resolveType(v.type);
      if (s && s->var == &v) s->type = t;
      if (v.init) {
        Scope empty(nullptr);
        Type got = checkExpr(*v.init, empty, t);
        expectAssignable(got, t, v.init->range);
        requireConstant(*v.init);
      }
      checkStorable(t, v.type.range);
    }
  }

  /// Robots and opaque values cannot live in a blackboard initialised from
  /// source; they come from ports and parameters.
  void checkStorable(const Type& t, const SourceRange& where) {
    if (t.kind == TypeKind::Robot) {
      diags_.report(DiagCode::E0200, where,
                    "a variable cannot hold a robot; pass robots as tree parameters");
    }
  }

  /// Whether `e` can be computed at compile time; reports E0209 if not.
  bool requireConstant(const Expr& e) {
    const Expr* bad = firstNonConstant(e);
    if (!bad) return true;
    diags_.report(DiagCode::E0209, bad->range, "this value must be known at compile time");
    return false;
  }
  static const Expr* firstNonConstant(const Expr& e) {
    switch (e.kind) {
      case ExprKind::Name: {
        const Symbol* s = e.as<NameExpr>().symbol;
        return !s || s->kind == SymbolKind::Const ? nullptr : &e;
      }
      case ExprKind::Member:
        return firstNonConstant(*e.as<MemberExpr>().base);
      case ExprKind::Index: {
        auto& i = e.as<IndexExpr>();
        if (auto* b = firstNonConstant(*i.base)) return b;
        return firstNonConstant(*i.index);
      }
      case ExprKind::Call: {
        auto& c = e.as<CallExpr>();
        if (c.target && c.target->kind != SymbolKind::Builtin) return &e;
        for (const Arg& a : c.args) {
          if (auto* b = firstNonConstant(*a.value)) return b;
        }
        return nullptr;
      }
      case ExprKind::Unary:
        return firstNonConstant(*e.as<UnaryExpr>().operand);
      case ExprKind::Binary: {
        auto& b = e.as<BinaryExpr>();
        if (auto* l = firstNonConstant(*b.lhs)) return l;
        return firstNonConstant(*b.rhs);
      }
      case ExprKind::Array:
        for (const ExprPtr& el : e.as<ArrayLit>().elements) {
          if (auto* b = firstNonConstant(*el)) return b;
        }
        return nullptr;
      default:
        return nullptr;
    }
  }

  void expectAssignable(const Type& got, const Type& want, const SourceRange& where) {
    if (assignable(got, want)) return;
    diags_.report(DiagCode::E0200, where, "expected `{}`, found `{}`", want.str(), got.str());
  }

  // ---------------------------------------------------------- expressions

  /// Checks a value expression. `expected` guides empty array literals.
  Type checkExpr(Expr& e, Scope& scope, const Type& expected = Type::error()) {
    e.type = checkExprInner(e, scope, expected);
    return e.type;
  }

  Type checkExprInner(Expr& e, Scope& scope, const Type& expected) {
    switch (e.kind) {
      case ExprKind::Int:
        return Type::of(TypeKind::Int);
      case ExprKind::Float:
        return Type::of(TypeKind::Float);
      case ExprKind::Duration:
        return Type::of(TypeKind::Duration);
      case ExprKind::String:
        return Type::of(TypeKind::String);
      case ExprKind::Bool:
        return Type::of(TypeKind::Bool);
      case ExprKind::Error:
        return Type::error();
      case ExprKind::Name:
        return checkName(e.as<NameExpr>(), scope);
      case ExprKind::Member:
        return checkMember(e.as<MemberExpr>(), scope);
      case ExprKind::Index: {
        auto& i = e.as<IndexExpr>();
        Type base = checkExpr(*i.base, scope);
        Type index = checkExpr(*i.index, scope);
        if (!index.isError() && !(index.kind == TypeKind::Int && !index.isArray())) {
          diags_.report(DiagCode::E0205, i.index->range, "an index is an `int`, found `{}`",
                        index.str());
        }
        if (base.isError()) return base;
        if (!base.isArray()) {
          diags_.report(DiagCode::E0205, i.base->range, "`{}` is not an array", base.str());
          return Type::error();
        }
        return base.element();
      }
      case ExprKind::Call:
        return checkValueCall(e.as<CallExpr>(), scope);
      case ExprKind::Unary: {
        auto& u = e.as<UnaryExpr>();
        Type t = checkExpr(*u.operand, scope);
        if (t.isError()) return t;
        bool ok = u.op == UnaryOp::Not ? t == Type::of(TypeKind::Bool)
                                       : t.isNumeric() || t == Type::of(TypeKind::Duration);
        if (!ok) {
          diags_.report(DiagCode::E0204, e.range, "cannot apply `{}` to `{}`", spelling(u.op),
                        t.str());
          return Type::error();
        }
        return t;
      }
      case ExprKind::Binary:
        return checkBinary(e.as<BinaryExpr>(), scope);
      case ExprKind::Array: {
        auto& a = e.as<ArrayLit>();
        Type elem = expected.isArray() ? expected.element() : Type::error();
        bool known = expected.isArray();
        for (ExprPtr& el : a.elements) {
          Type t = checkExpr(*el, scope, elem);
          if (t.isError()) continue;
          if (!known) {
            elem = t;
            known = true;
          } else if (elem.kind == TypeKind::Int && t.kind == TypeKind::Float &&
                     !expected.isArray()) {
            elem = t;
          } else if (!assignable(t, elem)) {
            diags_.report(DiagCode::E0200, el->range, "array elements are `{}`, found `{}`",
                          elem.str(), t.str());
          }
        }
        if (!known) {
          if (a.elements.empty()) {
            diags_.report(DiagCode::E0200, e.range,
                          "the element type of an empty array is not known here");
          }
          return Type::error();
        }
        return elem.arrayOf();
      }
    }
    return Type::error();
  }

  Type checkName(NameExpr& n, Scope& scope) {
    Symbol* s = scope.find(n.name);
    if (!s) s = lookupGlobal(n.name);
    if (!s) {
      auto& d = diags_.report(DiagCode::E0100, n.range, "unknown name `{}`", n.name);
      std::vector<std::string> names =
          globalNames({SymbolKind::Const, SymbolKind::GlobalVar, SymbolKind::Robot});
      scope.collectNames(names);
      suggest(d, n.name, names);
      return Type::error();
    }
    n.symbol = s;
    ++s->reads;
    noteUse(s, n.range);
    switch (s->kind) {
      case SymbolKind::Const:
      case SymbolKind::LocalVar:
      case SymbolKind::Param:
      case SymbolKind::LoopRobot:
        return s->type;
      case SymbolKind::GlobalVar:
        if (ctx_.on_robot) {
          diags_
              .report(DiagCode::E0303, n.range,
                      "`{}` is a planner variable; a robot tree cannot read it", n.name)
              .notes.push_back({s->range, "pass it to the tree as a parameter instead"});
          return Type::error();
        }
        return s->type;
      case SymbolKind::Robot:
        if (ctx_.on_robot) {
          diags_.report(DiagCode::E0303, n.range,
                        "a robot tree cannot name the robot `{}`; robot trees run on their own "
                        "robot",
                        n.name);
          return Type::error();
        }
        return s->type;
      default:
        diags_.report(DiagCode::E0200, n.range, "the {} `{}` is not a value", describe(s->kind),
                      n.name);
        return Type::error();
    }
  }

  Type checkMember(MemberExpr& m, Scope& scope) {
    Type base = checkExpr(*m.base, scope);
    if (base.isError()) return base;
    if (base == Type::of(TypeKind::Pose2D) &&
        (m.member.name == "x" || m.member.name == "y" || m.member.name == "yaw")) {
      return Type::of(TypeKind::Float);
    }
    auto& d = diags_.report(DiagCode::E0206, m.member.range, "`{}` has no field `{}`", base.str(),
                            m.member.name);
    if (base == Type::of(TypeKind::Pose2D)) {
      d.notes.push_back({{}, "a Pose2D has the fields x, y and yaw"});
    } else if (base.kind == TypeKind::Robot) {
      d.notes.push_back({{}, "to run a node on a robot, call it: `r.Node(...)`"});
    }
    return Type::error();
  }

  Type checkBinary(BinaryExpr& b, Scope& scope) {
    Type l = checkExpr(*b.lhs, scope);
    Type r = checkExpr(*b.rhs, scope);
    if (l.isError() || r.isError()) return Type::error();
    const Type k_bool = Type::of(TypeKind::Bool), k_int = Type::of(TypeKind::Int),
               k_float = Type::of(TypeKind::Float), k_dur = Type::of(TypeKind::Duration),
               k_str = Type::of(TypeKind::String);
    auto numeric = [](const Type& t) { return t.isNumeric(); };
    std::optional<Type> result;
    switch (b.op) {
      case BinaryOp::Add:
      case BinaryOp::Sub:
        if (numeric(l) && numeric(r))
          result = l == k_int && r == k_int ? k_int : k_float;
        else if (l == k_dur && r == k_dur)
          result = k_dur;
        else if (b.op == BinaryOp::Add && l == k_str && r == k_str)
          result = k_str;
        break;
      case BinaryOp::Mul:
        if (numeric(l) && numeric(r))
          result = l == k_int && r == k_int ? k_int : k_float;
        else if ((l == k_dur && numeric(r)) || (numeric(l) && r == k_dur))
          result = k_dur;
        break;
      case BinaryOp::Div:
        if (numeric(l) && numeric(r))
          result = l == k_int && r == k_int ? k_int : k_float;
        else if (l == k_dur && numeric(r))
          result = k_dur;
        else if (l == k_dur && r == k_dur)
          result = k_float;
        break;
      case BinaryOp::Mod:
        if (l == k_int && r == k_int) result = k_int;
        break;
      case BinaryOp::Lt:
      case BinaryOp::Le:
      case BinaryOp::Gt:
      case BinaryOp::Ge:
        if ((numeric(l) && numeric(r)) || (l == k_dur && r == k_dur) ||
            (l == k_str && r == k_str)) {
          result = k_bool;
        }
        break;
      case BinaryOp::Eq:
      case BinaryOp::Ne:
        if ((numeric(l) && numeric(r)) ||
            (l == r && !l.isArray() && l.kind != TypeKind::Opaque && l.kind != TypeKind::Robot)) {
          result = k_bool;
        }
        break;
      case BinaryOp::And:
      case BinaryOp::Or:
        if (l == k_bool && r == k_bool) result = k_bool;
        break;
    }
    if (!result) {
      diags_.report(DiagCode::E0204, b.range, "cannot apply `{}` to `{}` and `{}`", spelling(b.op),
                    l.str(), r.str());
      return Type::error();
    }
    return *result;
  }

  /// The symbol a call's callee names, and the robot before the dot.
  struct Callee {
    Symbol* target = nullptr;
    Expr* robot_expr = nullptr;
    SourceRange name_range;
    std::string name;
  };
  std::optional<Callee> resolveCallee(CallExpr& c) {
    Callee out;
    if (c.callee->kind == ExprKind::Name) {
      auto& n = c.callee->as<NameExpr>();
      out.name = n.name;
      out.name_range = n.range;
    } else if (c.callee->kind == ExprKind::Member) {
      auto& m = c.callee->as<MemberExpr>();
      out.name = m.member.name;
      out.name_range = m.member.range;
      out.robot_expr = m.base.get();
    } else {
      diags_.report(DiagCode::E0114, c.callee->range, "this expression cannot be called");
      return std::nullopt;
    }
    out.target = lookupGlobal(out.name);
    if (!out.target) {
      auto& d = diags_.report(DiagCode::E0100, out.name_range, "unknown name `{}`", out.name);
      suggest(d, out.name,
              globalNames({SymbolKind::Action, SymbolKind::Condition, SymbolKind::Tree,
                           SymbolKind::Builtin}));
      return std::nullopt;
    }
    ++out.target->reads;
    noteUse(out.target, out.name_range);
    c.target = out.target;
    return out;
  }

  static bool isNodeSymbol(const Symbol* s) {
    return s && (s->kind == SymbolKind::Action || s->kind == SymbolKind::Condition ||
                 s->kind == SymbolKind::Tree);
  }

  /// A call in value position: only the builtin functions qualify.
  Type checkValueCall(CallExpr& c, Scope& scope) {
    std::optional<Callee> callee = resolveCallee(c);
    if (!callee) {
      for (Arg& a : c.args) checkExpr(*a.value, scope);
      return Type::error();
    }
    if (isNodeSymbol(callee->target)) {
      diags_.report(DiagCode::E0207, c.range,
                    "the {} `{}` is a node, not a value; call it as a statement or as the "
                    "condition of `if`/`while`",
                    describe(callee->target->kind), callee->name);
      return Type::error();
    }
    if (callee->target->kind != SymbolKind::Builtin || callee->robot_expr) {
      diags_.report(DiagCode::E0114, callee->name_range, "the {} `{}` cannot be called",
                    describe(callee->target->kind), callee->name);
      return Type::error();
    }
    return checkBuiltin(c, callee->name, scope);
  }

  Type checkBuiltin(CallExpr& c, const std::string& name, Scope& scope) {
    std::vector<Type> types;
    for (Arg& a : c.args) {
      if (a.name) {
        diags_.report(DiagCode::E0108, a.name->range, "`{}` takes positional arguments only", name);
      }
      types.push_back(checkExpr(*a.value, scope));
    }
    auto arity = [&](std::size_t n) {
      if (c.args.size() == n) return true;
      diags_.report(c.args.size() < n ? DiagCode::E0110 : DiagCode::E0111, c.range,
                    "`{}` takes {} argument{}, found {}", name, n, n == 1 ? "" : "s",
                    c.args.size());
      return false;
    };
    auto expect = [&](std::size_t i, auto pred, const char* what) {
      if (types[i].isError() || pred(types[i])) return true;
      diags_.report(DiagCode::E0200, c.args[i].value->range, "expected {}, found `{}`", what,
                    types[i].str());
      return false;
    };
    auto num = [](const Type& t) { return t.isNumeric(); };
    auto num_or_dur = [](const Type& t) {
      return t.isNumeric() || t == Type::of(TypeKind::Duration);
    };
    if (name == "Pose2D") {
      if (!arity(3)) return Type::of(TypeKind::Pose2D);
      for (std::size_t i = 0; i < 3; ++i) expect(i, num, "a number");
      return Type::of(TypeKind::Pose2D);
    }
    if (name == "len") {
      if (!arity(1)) return Type::of(TypeKind::Int);
      expect(
          0, [](const Type& t) { return t.isArray() || t == Type::of(TypeKind::String); },
          "an array or a string");
      return Type::of(TypeKind::Int);
    }
    if (name == "abs") {
      if (!arity(1) || !expect(0, num_or_dur, "a number or duration")) return Type::error();
      return types[0];
    }
    // min, max
    if (!arity(2)) return Type::error();
    if (!expect(0, num_or_dur, "a number or duration") ||
        !expect(1, num_or_dur, "a number or duration")) {
      return Type::error();
    }
    if (types[0].isNumeric() && types[1].isNumeric()) {
      return types[0] == types[1] ? types[0] : Type::of(TypeKind::Float);
    }
    if (types[0] != types[1]) {
      diags_.report(DiagCode::E0204, c.range, "`{}` of `{}` and `{}`", name, types[0].str(),
                    types[1].str());
      return Type::error();
    }
    return types[0];
  }

  // ------------------------------------------------------------ node calls

  /// Checks a call in node position: action, condition or tree, perhaps on
  /// a robot. Returns what it can return.
  Outcomes checkNodeCall(CallExpr& c, Scope& scope) {
    c.type = Type::of(TypeKind::Void);
    std::optional<Callee> callee = resolveCallee(c);
    if (!callee) {
      for (Arg& a : c.args) checkExpr(*a.value, scope);
      return {};
    }
    Symbol* target = callee->target;
    if (!isNodeSymbol(target)) {
      auto& d = diags_.report(DiagCode::E0207, c.range, "the {} `{}` is not a node",
                              describe(target->kind), callee->name);
      if (target->kind == SymbolKind::Builtin) {
        d.notes.push_back({{}, "to test a value, write `check <condition>;`"});
      }
      return {};
    }
    if (callee->robot_expr)
      checkRobotTarget(c, *callee, scope);
    else
      checkLocalPlacement(c, *callee);

    if (target->kind == SymbolKind::Tree) {
      calls_[ctx_.tree].push_back({&target->decl->as<TreeDecl>(), c.range});
    }
    const std::vector<Port>& ports = target->kind == SymbolKind::Tree
                                         ? target->decl->as<TreeDecl>().params
                                         : target->decl->as<ActionDecl>().ports;
    bindArgs(c.args, ports, callee->name, describe(target->kind), scope, c.range);
    return knownOutcomes(*target);
  }

  /// `AlwaysSuccess` and friends have fixed outcomes; everything else may
  /// succeed or fail.
  static Outcomes knownOutcomes(const Symbol& s) {
    if (s.module != 0) return {};
    if (s.name == "AlwaysSuccess" || s.name == "Wait") return {true, false};
    if (s.name == "AlwaysFailure") return {false, true};
    return {};
  }

  static PlacementKind placementOf(const Symbol& s) {
    return s.kind == SymbolKind::Tree ? s.decl->as<TreeDecl>().placement.kind
                                      : s.decl->as<ActionDecl>().placement.kind;
  }
  static const std::string& placementType(const Symbol& s) {
    return s.kind == SymbolKind::Tree ? s.decl->as<TreeDecl>().placement.robot_type.name
                                      : s.decl->as<ActionDecl>().placement.robot_type.name;
  }
  static bool runsOnRobots(const Symbol& s) {
    PlacementKind p = placementOf(s);
    return p == PlacementKind::AnyRobot || p == PlacementKind::RobotType;
  }

  void checkRobotTarget(CallExpr& c, const Callee& callee, Scope& scope) {
    Expr& robot = *callee.robot_expr;
    Type t = checkExpr(robot, scope);
    if (t.isError()) return;
    if (t.kind != TypeKind::Robot || t.isArray()) {
      diags_.report(DiagCode::E0114, robot.range,
                    "`{}` is not a robot; `x.{}(...)` runs `{}` on the robot `x`", robotText(robot),
                    callee.name, callee.name);
      return;
    }
    if (robot.kind == ExprKind::Name) c.robot = robot.as<NameExpr>().symbol;
    const Symbol& target = *callee.target;
    PlacementKind p = placementOf(target);
    if (p == PlacementKind::Planner) {
      diags_
          .report(DiagCode::E0301, c.range, "the {} `{}` runs on the planner, not on a robot",
                  describe(target.kind), callee.name)
          .notes.push_back({target.range, "declared `on planner` here"});
    } else if (target.kind == SymbolKind::Tree && p == PlacementKind::Unspecified) {
      diags_
          .report(DiagCode::E0301, c.range,
                  "the tree `{}` is a planner tree; to run it on a robot declare it `on robot` "
                  "or `on <robot type>`",
                  callee.name)
          .notes.push_back({target.range, "declared here"});
    } else if (p == PlacementKind::RobotType && placementType(target) != t.name) {
      diags_
          .report(DiagCode::E0302, c.range, "the {} `{}` runs on `{}` robots, not on `{}`",
                  describe(target.kind), callee.name, placementType(target),
                  t.name.empty() ? "any robot" : t.name)
          .notes.push_back({target.range, "declared here"});
    }
  }

  static std::string robotText(const Expr& e) {
    return e.kind == ExprKind::Name ? e.as<NameExpr>().name : std::string("this");
  }

  void checkLocalPlacement(CallExpr& c, const Callee& callee) {
    const Symbol& target = *callee.target;
    PlacementKind p = placementOf(target);
    if (!ctx_.on_robot) {
      if (runsOnRobots(target)) {
        auto& d = diags_.report(DiagCode::E0300, c.range,
                                "the {} `{}` runs on a robot; say which: `r.{}(...)`",
                                describe(target.kind), callee.name, callee.name);
        if (!program_->robots.empty()) {
          d.notes.push_back(
              {{},
               fmt::format("for example `{}.{}(...)`", program_->robots[0]->name, callee.name)});
        }
      }
      return;
    }
    if (p == PlacementKind::Planner ||
        (target.kind == SymbolKind::Tree && p == PlacementKind::Unspecified)) {
      diags_
          .report(DiagCode::E0301, c.range,
                  "the {} `{}` runs on the planner; robot trees "
                  "cannot call it",
                  describe(target.kind), callee.name)
          .notes.push_back({target.range, "declared here"});
    } else if (p == PlacementKind::RobotType &&
               (ctx_.robot_type.empty() || placementType(target) != ctx_.robot_type)) {
      diags_
          .report(DiagCode::E0302, c.range,
                  "the {} `{}` runs on `{}` robots, but this tree "
                  "runs on {}",
                  describe(target.kind), callee.name, placementType(target),
                  ctx_.robot_type.empty() ? "any robot" : "`" + ctx_.robot_type + "`")
          .notes.push_back({target.range, "declared here"});
    }
  }

  /// Binds positional and named arguments to ports and checks each.
  void bindArgs(std::vector<Arg>& args, const std::vector<Port>& ports, const std::string& callee,
                const char* what, Scope& scope, const SourceRange& call_range) {
    std::vector<const Arg*> bound(ports.size(), nullptr);
    bool saw_named = false, rejected = false;
    std::size_t positional = 0;
    for (Arg& a : args) {
      int index = -1;
      if (a.name) {
        saw_named = true;
        for (std::size_t i = 0; i < ports.size(); ++i) {
          if (ports[i].name.name == a.name->name) index = static_cast<int>(i);
        }
        if (index < 0) {
          rejected = true;
          std::vector<std::string> names;
          for (const Port& p : ports) names.push_back(p.name.name);
          auto& d = diags_.report(DiagCode::E0108, a.name->range, "the {} `{}` has no port `{}`",
                                  what, callee, a.name->name);
          if (std::string near = closestMatch(a.name->name, names); !near.empty()) {
            d.notes.push_back({{}, fmt::format("did you mean `{}`?", near)});
          }
        }
      } else if (saw_named) {
        rejected = true;
        diags_.report(DiagCode::E0112, a.range, "positional arguments come before named ones");
      } else if (positional < ports.size()) {
        index = static_cast<int>(positional++);
      } else {
        diags_.report(DiagCode::E0111, a.range, "the {} `{}` takes {} argument{}", what, callee,
                      ports.size(), ports.size() == 1 ? "" : "s");
      }
      if (index < 0) {
        checkExpr(*a.value, scope);
        continue;
      }
      if (bound[static_cast<std::size_t>(index)]) {
        diags_
            .report(DiagCode::E0109, a.range, "`{}` is given twice",
                    ports[static_cast<std::size_t>(index)].name.name)
            .notes.push_back({bound[static_cast<std::size_t>(index)]->range, "first given here"});
        checkExpr(*a.value, scope);
        continue;
      }
      bound[static_cast<std::size_t>(index)] = &a;
      a.port = index;
      checkArg(a, ports[static_cast<std::size_t>(index)], scope);
    }
    for (std::size_t i = 0; i < ports.size(); ++i) {
      const Port& p = ports[i];
      // A rejected argument was probably meant for the missing port.
      if (!bound[i] && p.dir == PortDir::In && !p.default_value && !rejected) {
        diags_
            .report(DiagCode::E0110, call_range, "the {} `{}` needs `{}` ({})", what, callee,
                    p.name.name, port_types_[&p].str())
            .notes.push_back({p.range, "the port is declared here"});
      }
    }
  }

  void checkArg(Arg& a, const Port& p, Scope& scope) {
    const Type& want = port_types_[&p];
    if (p.dir == PortDir::Out) {
      if (a.name && !a.output) {
        diags_.report(DiagCode::E0202, a.range, "`{}` is an output port: write `{} -> variable`",
                      p.name.name, p.name.name);
      }
      Type got = checkAssignTarget(*a.value, scope, /*viaPort=*/true);
      if (!got.isError() && !assignable(want, got)) {
        diags_.report(DiagCode::E0200, a.value->range,
                      "the port `{}` gives `{}`, which cannot be stored in `{}`", p.name.name,
                      want.str(), got.str());
      }
      return;
    }
    if (a.output) {
      diags_.report(DiagCode::E0202, a.range, "`{}` is an input port: write `{} = value`",
                    p.name.name, p.name.name);
    }
    Type got = checkExpr(*a.value, scope, want);
    expectAssignable(got, want, a.value->range);
  }

  /// Checks the left side of an assignment or an output binding: a writable
  /// variable. Writing does not count as reading.
  Type checkAssignTarget(Expr& target, Scope& scope, bool via_port) {
    if (target.kind != ExprKind::Name) {
      checkExpr(target, scope);
      diags_.report(via_port ? DiagCode::E0201 : DiagCode::E0203, target.range,
                    via_port ? "an output port writes to a variable: `port -> name`"
                             : "only a variable can be assigned");
      return Type::error();
    }
    auto& n = target.as<NameExpr>();
    Symbol* s = scope.find(n.name);
    if (!s) s = lookupGlobal(n.name);
    if (!s) {
      auto& d = diags_.report(DiagCode::E0100, n.range, "unknown variable `{}`", n.name);
      std::vector<std::string> names = globalNames({SymbolKind::GlobalVar});
      scope.collectNames(names);
      suggest(d, n.name, names);
      d.notes.push_back({{}, fmt::format("declare it first: `var {}: <type>;`", n.name)});
      return Type::error();
    }
    n.symbol = s;
    target.type = s->type;
    bool writable = s->kind == SymbolKind::LocalVar ||
                    (s->kind == SymbolKind::GlobalVar && !ctx_.on_robot) ||
                    (s->kind == SymbolKind::Param && s->port && s->port->dir == PortDir::Out);
    if (!writable) {
      auto& d = diags_.report(via_port ? DiagCode::E0201 : DiagCode::E0203, n.range,
                              "cannot write to the {} `{}`", describe(s->kind), n.name);
      if (s->range.valid()) d.notes.push_back({s->range, "declared here"});
      return Type::error();
    }
    return s->type;
  }

  // ------------------------------------------------------------ statements

  void checkTrees(Module& m) {
    for (DeclPtr& d : m.decls) {
      if (d->kind != DeclKind::Tree) continue;
      checkTree(d->as<TreeDecl>());
    }
  }

  void checkTree(TreeDecl& tree) {
    ctx_ = TreeContext{&tree, false, {}};
    if (tree.placement.kind == PlacementKind::AnyRobot) ctx_.on_robot = true;
    if (tree.placement.kind == PlacementKind::RobotType) {
      ctx_.on_robot = true;
      ctx_.robot_type = tree.placement.robot_type.name;
    }
    Scope scope(nullptr);
    for (Port& p : tree.params) {
      Symbol* s = newSymbol(SymbolKind::Param, p.name.name, p.name.range);
      s->port = &p;
      s->owner = &tree;
      s->type = port_types_[&p];
      if (s->type.kind == TypeKind::Robot && ctx_.on_robot) {
        diags_.report(DiagCode::E0303, p.type.range,
                      "a robot tree cannot take a robot parameter; it runs on its own robot");
      }
      if (!scope.findHere(p.name.name)) scope.add(s);
      if (p.dir == PortDir::In) tree_locals_.push_back(s);
    }
    checkBlockBody(*tree.body, scope);
    if (tree.body->stmts.empty() || nodeCount(*tree.body) == 0) {
      diags_.report(DiagCode::E0304, tree.name.range, "the tree `{}` has no nodes", tree.name.name);
    }
  }

  static std::size_t nodeCount(const Block& b) {
    return static_cast<std::size_t>(
        std::count_if(b.stmts.begin(), b.stmts.end(),
                      [](const StmtPtr& s) { return s->kind != StmtKind::LocalVar; }));
  }

  /// A block's statements in a new scope; returns what the implicit sequence
  /// can return.
  Outcomes checkBlockBody(Block& block, Scope& parent) {
    Scope scope(&parent);
    std::vector<Outcomes> children;
    std::vector<Stmt*> nodes;
    for (StmtPtr& s : block.stmts) {
      Outcomes o = checkStmt(*s, scope);
      if (s->kind == StmtKind::LocalVar) continue;
      children.push_back(o);
      nodes.push_back(s.get());
    }
    return sequenceOutcomes(children, nodes);
  }

  Outcomes sequenceOutcomes(const std::vector<Outcomes>& children,
                            const std::vector<Stmt*>& nodes) {
    Outcomes out{true, false};
    for (std::size_t i = 0; i < children.size(); ++i) {
      out.failure |= children[i].failure;
      if (!children[i].success) {
        out.success = false;
        if (i + 1 < children.size()) warnUnreachable(*nodes[i + 1], *nodes[i], "succeed");
        break;
      }
    }
    return out;
  }

  void warnUnreachable(const Stmt& node, const Stmt& cause, const char* never) {
    diags_.report(DiagCode::W0002, node.range, "this node never runs")
        .notes.push_back({cause.range, fmt::format("the node before it never {}s", never)});
  }

  Outcomes checkStmt(Stmt& s, Scope& scope) {
    switch (s.kind) {
      case StmtKind::Block:
        return checkBlockBody(s.as<Block>(), scope);
      case StmtKind::LocalVar: {
        auto& l = s.as<LocalVarStmt>();
        Type t = resolveType(l.var.type);
        checkStorable(t, l.var.type.range);
        if (l.var.init) {
          Type got = checkExpr(*l.var.init, scope, t);
          expectAssignable(got, t, l.var.init->range);
        }
        Symbol* sym = newSymbol(SymbolKind::LocalVar, l.var.name.name, l.var.name.range);
        sym->var = &l.var;
        sym->owner = ctx_.tree;
        sym->type = t;
        l.symbol = sym;
        if (Symbol* prev = scope.find(l.var.name.name);
            prev && (prev->kind == SymbolKind::LocalVar || prev->kind == SymbolKind::Param)) {
          diags_
              .report(DiagCode::E0101, l.var.name.range, "`{}` is already defined in this tree",
                      l.var.name.name)
              .notes.push_back({prev->range, "defined here"});
        }
        scope.add(sym);
        tree_locals_.push_back(sym);
        return {true, false};
      }
      case StmtKind::Composite:
        return checkComposite(s.as<CompositeStmt>(), scope);
      case StmtKind::Decorator:
        return checkDecorator(s.as<DecoratorStmt>(), scope);
      case StmtKind::If: {
        auto& i = s.as<IfStmt>();
        Outcomes cond = checkCondition(*i.cond, scope);
        Outcomes then = checkBlockBody(*i.then, scope);
        requireChildren(*i.then, 1, SIZE_MAX, i.cond->range, "`if`");
        Outcomes otherwise{false, true};  // no else: FAILURE when the condition fails
        if (i.otherwise) otherwise = checkStmt(*i.otherwise, scope);
        if (!cond.success) then = {false, false};
        if (!cond.failure) otherwise = {false, false};
        return {then.success || otherwise.success, then.failure || otherwise.failure};
      }
      case StmtKind::While: {
        auto& w = s.as<WhileStmt>();
        checkCondition(*w.cond, scope);
        checkBlockBody(*w.body, scope);
        requireChildren(*w.body, 1, SIZE_MAX, w.cond->range, "`while`");
        if (w.otherwise) checkBlockBody(*w.otherwise, scope);
        return {};
      }
      case StmtKind::ForEach: {
        auto& f = s.as<ForEachStmt>();
        if (ctx_.on_robot) {
          diags_.report(DiagCode::E0303, f.range,
                        "`for each` over robots belongs in a planner tree");
        }
        Symbol* type = robotTypeNamed(f.robot_type);
        Scope inner(&scope);
        Symbol* var = newSymbol(SymbolKind::LoopRobot, f.var.name, f.var.range);
        var->owner = ctx_.tree;
        var->type = type ? type->type : Type::error();
        f.symbol = var;
        inner.add(var);
        checkBlockBody(*f.body, inner);
        requireChildren(*f.body, 1, SIZE_MAX, f.range, "`for each`");
        return {true, true};
      }
      case StmtKind::Check: {
        auto& c = s.as<CheckStmt>();
        Type t = checkExpr(*c.cond, scope);
        if (!t.isError() && t != Type::of(TypeKind::Bool)) {
          diags_.report(DiagCode::E0200, c.cond->range, "`check` needs a `bool`, found `{}`",
                        t.str());
        }
        if (c.cond->kind == ExprKind::Bool) {
          bool v = c.cond->as<BoolLit>().value;
          return {v, !v};
        }
        return {};
      }
      case StmtKind::Call: {
        auto& c = s.as<CallStmt>();
        if (c.call->kind != ExprKind::Call) {
          checkExpr(*c.call, scope);
          diags_.report(DiagCode::E0207, c.call->range,
                        "this expression is not a node; to test it, write `check <expr>;`");
          return {};
        }
        return checkNodeCall(c.call->as<CallExpr>(), scope);
      }
      case StmtKind::Assign: {
        auto& a = s.as<AssignStmt>();
        Type want = checkAssignTarget(*a.target, scope, /*viaPort=*/false);
        Type got = checkExpr(*a.value, scope, want);
        if (!want.isError()) expectAssignable(got, want, a.value->range);
        return {true, false};
      }
    }
    return {};
  }

  /// The condition of `if`/`while`: a node call, `!` of one, or a boolean
  /// expression.
  Outcomes checkCondition(Expr& cond, Scope& scope) {
    Expr* inner = &cond;
    bool inverted = false;
    if (cond.kind == ExprKind::Unary && cond.as<UnaryExpr>().op == UnaryOp::Not &&
        cond.as<UnaryExpr>().operand->kind == ExprKind::Call) {
      inner = cond.as<UnaryExpr>().operand.get();
      inverted = true;
    }
    if (inner->kind == ExprKind::Call) {
      auto& call = inner->as<CallExpr>();
      const Symbol* s = nullptr;
      if (call.callee->kind == ExprKind::Name) s = lookupGlobal(call.callee->as<NameExpr>().name);
      if (call.callee->kind == ExprKind::Member) {
        s = lookupGlobal(call.callee->as<MemberExpr>().member.name);
      }
      if (isNodeSymbol(s)) {
        Outcomes o = checkNodeCall(call, scope);
        if (inverted) cond.type = Type::of(TypeKind::Void);
        return inverted ? Outcomes{o.failure, o.success} : o;
      }
    }
    Type t = checkExpr(cond, scope);
    if (!t.isError() && t != Type::of(TypeKind::Bool)) {
      diags_.report(DiagCode::E0200, cond.range, "a condition is a `bool`, found `{}`", t.str());
    }
    if (cond.kind == ExprKind::Bool) {
      bool v = cond.as<BoolLit>().value;
      return {v, !v};
    }
    return {};
  }

  void requireChildren(const Block& body, std::size_t min, std::size_t max,
                       const SourceRange& where, const std::string& what) {
    std::size_t n = nodeCount(body);
    if (n >= min && n <= max) return;
    if (max == min) {
      diags_.report(DiagCode::E0304, where, "{} takes exactly {} child node{}, found {}", what, min,
                    min == 1 ? "" : "s", n);
    } else if (n < min) {
      diags_.report(DiagCode::E0304, where, "{} needs at least {} child node{}", what, min,
                    min == 1 ? "" : "s");
    }
  }

  /// The arguments of a control node: `name = constant`, checked by type.
  struct ParamSpec {
    const char* name;
    TypeKind type;
    bool required;
  };
  std::map<std::string, const Expr*> checkControlArgs(std::vector<Arg>& args,
                                                      std::initializer_list<ParamSpec> specs,
                                                      const std::string& node, Scope& scope,
                                                      const SourceRange& where) {
    std::map<std::string, const Expr*> out;
    std::size_t positional = 0;
    std::vector<ParamSpec> list(specs);
    for (Arg& a : args) {
      const ParamSpec* spec = nullptr;
      if (a.name) {
        for (const ParamSpec& p : list) {
          if (a.name->name == p.name) spec = &p;
        }
        if (!spec) {
          std::vector<std::string> names;
          for (const ParamSpec& p : list) names.emplace_back(p.name);
          auto& d = diags_.report(DiagCode::E0208, a.name->range, "`{}` has no argument `{}`", node,
                                  a.name->name);
          if (names.empty())
            d.notes.push_back({{}, fmt::format("`{}` takes no arguments", node)});
          else if (std::string near = closestMatch(a.name->name, names); !near.empty())
            d.notes.push_back({{}, fmt::format("did you mean `{}`?", near)});
        }
      } else if (positional < list.size() && list.size() == 1) {
        spec = &list[positional++];
      } else {
        diags_.report(DiagCode::E0208, a.range,
                      list.empty()
                          ? fmt::format("`{}` takes no arguments", node)
                          : fmt::format("name the arguments of `{}`: `name = value`", node));
      }
      if (!spec) {
        checkExpr(*a.value, scope);
        continue;
      }
      if (out.count(spec->name)) {
        diags_.report(DiagCode::E0109, a.range, "`{}` is given twice", spec->name);
        continue;
      }
      Type got = checkExpr(*a.value, scope);
      if (!got.isError() && got != Type::of(spec->type)) {
        diags_.report(DiagCode::E0208, a.value->range, "`{}` of `{}` is a `{}`, found `{}`",
                      spec->name, node, Type::of(spec->type).str(), got.str());
        continue;
      }
      if (!requireConstant(*a.value)) continue;
      out[spec->name] = a.value.get();
    }
    for (const ParamSpec& p : list) {
      if (p.required && !out.count(p.name) &&
          std::none_of(args.begin(), args.end(),
                       [&](const Arg& a) { return !a.name || a.name->name == p.name; })) {
        diags_.report(DiagCode::E0208, where, "`{}` needs `{}`", node, p.name);
      }
    }
    return out;
  }

  static std::optional<std::int64_t> intValue(const Expr* e) {
    if (!e) return std::nullopt;
    std::optional<Constant> v = foldConstant(*e);
    if (!v || v->kind != Constant::Kind::Int) return std::nullopt;
    return v->integer;
  }

  Outcomes checkComposite(CompositeStmt& c, Scope& scope) {
    std::string node = spelling(c.composite);
    std::map<std::string, const Expr*> args;
    switch (c.composite) {
      case CompositeKind::Parallel:
        args = checkControlArgs(
            c.args, {{"success", TypeKind::Int, false}, {"failure", TypeKind::Int, false}}, node,
            scope, c.keyword_range);
        break;
      case CompositeKind::ParallelAll:
        args = checkControlArgs(c.args, {{"max_failures", TypeKind::Int, false}}, node, scope,
                                c.keyword_range);
        break;
      case CompositeKind::Recovery:
        args = checkControlArgs(c.args, {{"retries", TypeKind::Int, false}}, node, scope,
                                c.keyword_range);
        break;
      default:
        checkControlArgs(c.args, {}, node, scope, c.keyword_range);
        break;
    }

    Scope inner(&scope);
    std::vector<Outcomes> children;
    std::vector<Stmt*> nodes;
    for (StmtPtr& s : c.body->stmts) {
      Outcomes o = checkStmt(*s, inner);
      if (s->kind == StmtKind::LocalVar) continue;
      children.push_back(o);
      nodes.push_back(s.get());
    }
    std::size_t n = children.size();
    if (c.composite == CompositeKind::Recovery) {
      requireChildren(*c.body, 2, 2, c.keyword_range, "`recovery`");
    } else {
      requireChildren(*c.body, 1, SIZE_MAX, c.keyword_range, "`" + node + "`");
    }
    // A negative count counts back from the number of children (`-1`: all of them), as the
    // runtime and BT.CPP resolve it; a count neither way can meet is refused here.
    auto within = [&](const char* name, std::int64_t lowest) {
      std::optional<std::int64_t> v = intValue(args[name]);
      if (!v) return;
      const std::int64_t count = static_cast<std::int64_t>(n);
      if (*v >= lowest && *v <= count) return;
      if (*v < 0 && *v >= -count) return;
      diags_.report(DiagCode::E0208, args[name]->range,
                    "`{}` must be between {} and {} (or -1 to -{}, counted back from the {} "
                    "child node{}), found {}",
                    name, lowest, count, count, count, count == 1 ? "" : "s", *v);
    };
    if (c.composite == CompositeKind::Parallel) {
      within("success", 1);
      within("failure", 1);
    }
    if (c.composite == CompositeKind::ParallelAll) within("max_failures", 0);
    if (c.composite == CompositeKind::Recovery) {
      if (auto v = intValue(args["retries"]); v && *v < 0) {
        diags_.report(DiagCode::E0208, args["retries"]->range, "`retries` cannot be negative");
      }
    }

    switch (c.composite) {
      case CompositeKind::Sequence:
      case CompositeKind::ReactiveSequence:
      case CompositeKind::MemorySequence:
      case CompositeKind::Pipeline:
        return sequenceOutcomes(children, nodes);
      case CompositeKind::Fallback:
      case CompositeKind::ReactiveFallback: {
        Outcomes out{false, true};
        for (std::size_t i = 0; i < n; ++i) {
          out.success |= children[i].success;
          if (!children[i].failure) {
            out.failure = false;
            if (i + 1 < n) warnUnreachable(*nodes[i + 1], *nodes[i], "fail");
            break;
          }
        }
        return out;
      }
      default: {
        Outcomes out{false, false};
        for (const Outcomes& o : children) {
          out.success |= o.success;
          out.failure |= o.failure;
        }
        return out;
      }
    }
  }

  Outcomes checkDecorator(DecoratorStmt& d, Scope& scope) {
    std::string node = spelling(d.decorator);
    std::map<std::string, const Expr*> args;
    switch (d.decorator) {
      case DecoratorKind::Repeat:
        args = checkControlArgs(d.args, {{"times", TypeKind::Int, false}}, node, scope,
                                d.keyword_range);
        break;
      case DecoratorKind::Retry:
        args = checkControlArgs(d.args, {{"times", TypeKind::Int, true}}, node, scope,
                                d.keyword_range);
        break;
      case DecoratorKind::Timeout:
      case DecoratorKind::Delay:
      case DecoratorKind::Throttle:
        args = checkControlArgs(d.args, {{"period", TypeKind::Duration, true}}, node, scope,
                                d.keyword_range);
        break;
      default:
        checkControlArgs(d.args, {}, node, scope, d.keyword_range);
        break;
    }
    if (auto v = intValue(args["times"]); v && *v < 1) {
      diags_.report(DiagCode::E0208, args["times"]->range, "`{}` needs a count of at least 1",
                    node);
    }
    Outcomes child = checkStmt(*d.body, scope);
    if (d.body->kind == StmtKind::Block) {
      requireChildren(d.body->as<Block>(), 1, SIZE_MAX, d.keyword_range, "`" + node + "`");
    }
    switch (d.decorator) {
      case DecoratorKind::Invert:
        return {child.failure, child.success};
      case DecoratorKind::ForceSuccess:
        return {child.success || child.failure, false};
      case DecoratorKind::ForceFailure:
        return {false, child.success || child.failure};
      case DecoratorKind::Repeat:
        if (!args.count("times")) return {false, child.failure};
        return child;
      case DecoratorKind::KeepRunning:
        return {false, child.failure};
      case DecoratorKind::Timeout:
        return {child.success, true};
      default:
        return child;
    }
  }

  // ------------------------------------------------------------- whole program

  void checkRecursion() {
    // Depth-first search over the tree call graph; a back edge closes a cycle.
    std::map<const TreeDecl*, int> state;  // 0 new, 1 on stack, 2 done
    std::vector<std::pair<const TreeDecl*, SourceRange>> stack;
    std::set<const TreeDecl*> reported;
    std::function<void(const TreeDecl*)> visit = [&](const TreeDecl* t) {
      state[t] = 1;
      for (const auto& edge : calls_[t]) {
        const TreeDecl* callee = edge.first;
        const SourceRange& where = edge.second;
        if (state[callee] == 1) {
          auto it =
              std::find_if(stack.begin(), stack.end(), [&](auto& e) { return e.first == callee; });
          if (reported.insert(callee).second) {
            auto& d = diags_.report(DiagCode::E0113, where,
                                    "the tree `{}` calls itself through this call; behavior trees "
                                    "cannot recurse",
                                    callee->name.name);
            for (auto e = it; e != stack.end(); ++e) {
              if (e + 1 != stack.end()) {
                d.notes.push_back(
                    {(e + 1)->second, fmt::format("`{}` calls `{}` here", e->first->name.name,
                                                  (e + 1)->first->name.name)});
              }
            }
          }
          continue;
        }
        if (state[callee] == 0) {
          stack.push_back({callee, where});
          visit(callee);
          stack.pop_back();
        }
      }
      state[t] = 2;
    };
    for (auto& [tree, _] : calls_) {
      if (state[tree] == 0) {
        stack.push_back({tree, tree->name.range});
        visit(tree);
        stack.pop_back();
      }
    }
  }

  void lintUnused() {
    for (Symbol* s : tree_locals_) {
      if (s->reads > 0 || s->name.empty() || s->name[0] == '_') continue;
      if (s->range.file != root_) continue;
      diags_
          .report(DiagCode::W0001, s->range, "the {} `{}` is never read", describe(s->kind),
                  s->name)
          .notes.push_back({{}, fmt::format("remove it, or name it `_{}` to keep it", s->name)});
    }
    for (auto& [name, s] : globals_) {
      if (s->kind == SymbolKind::GlobalVar && s->reads == 0 && s->module == root_ &&
          name[0] != '_') {
        diags_.report(DiagCode::W0001, s->range, "the planner variable `{}` is never read", name);
      }
    }
    for (Module* m : modules_) {
      if (m->file != root_) continue;
      for (DeclPtr& d : m->decls) {
        if (d->kind != DeclKind::Import) continue;
        auto& imp = d->as<ImportDecl>();
        if (imp.resolved == kNoFile) continue;
        if (!module_uses_.count({m->file, imp.resolved})) {
          diags_.report(DiagCode::W0003, imp.target_range, "nothing from `{}` is used", imp.target);
        }
      }
    }
  }

  const std::vector<Module*>& modules_;
  FileId root_;
  DiagnosticEngine& diags_;
  std::unique_ptr<Program> program_;
  std::map<std::string, Symbol*> globals_;
  std::map<const Port*, Type> port_types_;
  std::vector<Symbol*> tree_locals_;
  std::map<const TreeDecl*, std::vector<std::pair<const TreeDecl*, SourceRange>>> calls_;
  std::set<std::pair<FileId, FileId>> module_uses_;  ///< (using file, used module)
  SourceRange fleet_range_;
  TreeContext ctx_;
};

}  // namespace

std::unique_ptr<Program> analyze(const std::vector<ast::Module*>& modules, FileId root,
                                 DiagnosticEngine& diags) {
  return Analyzer(modules, root, diags).run();
}

}  // namespace canopy
