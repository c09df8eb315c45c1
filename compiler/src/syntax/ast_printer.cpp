#include "canopy/compiler/syntax/ast_printer.h"

#include <ostream>

namespace canopy {
namespace {

using namespace ast;

class AstPrinter {
 public:
  explicit AstPrinter(std::ostream& out) : out_(out) {}

  void module(const Module& m, const std::string& path) {
    out_ << "Module " << path << '\n';
    ++depth_;
    for (const DeclPtr& d : m.decls) decl(*d);
    --depth_;
  }

 private:
  struct Indent {
    int& depth;
    explicit Indent(int& d) : depth(d) { ++depth; }
    ~Indent() { --depth; }
  };

  std::ostream& line(std::string_view head, const SourceRange& r) {
    out_ << std::string(static_cast<std::size_t>(depth_) * 2, ' ') << head << " <" << r.begin.line
         << ':' << r.begin.column << '-' << r.end.line << ':' << r.end.column << '>';
    return out_;
  }
  void doc(const std::string& text) {
    if (text.empty()) return;
    Indent in(depth_);
    out_ << std::string(static_cast<std::size_t>(depth_) * 2, ' ') << "Doc \"" << escape(text)
         << "\"\n";
  }
  static std::string escape(const std::string& s) {
    std::string out;
    for (char c : s) {
      if (c == '\n')
        out += "\\n";
      else if (c == '"' || c == '\\')
        out += std::string("\\") + c;
      else
        out += c;
    }
    return out;
  }
  static std::string typeRef(const TypeRef& t) {
    std::string s = t.name.name;
    for (int i = 0; i < t.array_depth; ++i) s += "[]";
    return s;
  }

  void decl(const Decl& d) {
    switch (d.kind) {
      case DeclKind::Import: {
        auto& i = d.as<ImportDecl>();
        line(i.is_file ? "ImportFile" : "Import", d.range) << ' ' << i.target << '\n';
        break;
      }
      case DeclKind::Fleet: {
        line("Fleet", d.range) << '\n';
        Indent in(depth_);
        for (const FleetMember& m : d.as<FleetDecl>().members) fleetMember(m);
        break;
      }
      case DeclKind::Type:
        line("Type", d.range) << ' ' << d.as<TypeDecl>().name.name << '\n';
        break;
      case DeclKind::Const:
        varDecl("Const", d.as<ConstDecl>().var, d.range);
        break;
      case DeclKind::Var:
        varDecl("Var", d.as<GlobalVarDecl>().var, d.range);
        break;
      case DeclKind::Action: {
        auto& a = d.as<ActionDecl>();
        line(a.is_condition ? "Condition" : "Action", d.range)
            << ' ' << a.name.name << placement(a.placement) << '\n';
        Indent in(depth_);
        for (const Port& p : a.ports) port(p);
        break;
      }
      case DeclKind::Tree: {
        auto& t = d.as<TreeDecl>();
        line("Tree", d.range) << ' ' << t.name.name << placement(t.placement) << '\n';
        Indent in(depth_);
        for (const Port& p : t.params) port(p);
        stmt(*t.body);
        break;
      }
    }
    doc(d.doc);
  }

  static std::string placement(const Placement& p) {
    switch (p.kind) {
      case PlacementKind::Unspecified:
        return "";
      case PlacementKind::Planner:
        return " on planner";
      case PlacementKind::AnyRobot:
        return " on robot";
      case PlacementKind::RobotType:
        return " on " + p.robot_type.name;
    }
    return "";
  }

  void fleetMember(const FleetMember& m) {
    static constexpr const char* kNames[] = {"Planner", "RobotType", "Robots", "OpenRobots"};
    std::ostream& o = line(kNames[static_cast<int>(m.kind)], m.range);
    for (const Ident& n : m.names) o << ' ' << n.name;
    if (!m.robot_type.name.empty()) o << " : " << m.robot_type.name;
    o << '\n';
    Indent in(depth_);
    for (const Setting& s : m.settings) {
      line("Setting", s.range) << ' ' << s.key.name << '\n';
      Indent in2(depth_);
      expr(*s.value);
    }
    doc(m.doc);
  }

  void varDecl(std::string_view head, const VarDecl& v, const SourceRange& r) {
    line(head, r) << ' ' << v.name.name << ": " << typeRef(v.type) << '\n';
    if (v.init) {
      Indent in(depth_);
      expr(*v.init);
    }
  }

  void port(const Port& p) {
    line(p.dir == PortDir::Out ? "Out" : "In", p.range)
        << ' ' << p.name.name << ": " << typeRef(p.type) << '\n';
    if (p.default_value) {
      Indent in(depth_);
      expr(*p.default_value);
    }
  }

  void args(const std::vector<Arg>& list) {
    for (const Arg& a : list) {
      std::ostream& o = line("Arg", a.range);
      if (a.name) o << ' ' << a.name->name << (a.output ? " ->" : " =");
      o << '\n';
      Indent in(depth_);
      expr(*a.value);
    }
  }

  void stmt(const Stmt& s) {
    switch (s.kind) {
      case StmtKind::Block: {
        line("Block", s.range) << '\n';
        Indent in(depth_);
        for (const StmtPtr& c : s.as<Block>().stmts) stmt(*c);
        break;
      }
      case StmtKind::LocalVar:
        varDecl("LocalVar", s.as<LocalVarStmt>().var, s.range);
        break;
      case StmtKind::Composite: {
        auto& c = s.as<CompositeStmt>();
        line("Composite", s.range) << ' ' << spelling(c.composite) << '\n';
        Indent in(depth_);
        args(c.args);
        stmt(*c.body);
        break;
      }
      case StmtKind::Decorator: {
        auto& c = s.as<DecoratorStmt>();
        line("Decorator", s.range) << ' ' << spelling(c.decorator) << '\n';
        Indent in(depth_);
        args(c.args);
        stmt(*c.body);
        break;
      }
      case StmtKind::If: {
        auto& c = s.as<IfStmt>();
        line("If", s.range) << '\n';
        Indent in(depth_);
        expr(*c.cond);
        stmt(*c.then);
        if (c.otherwise) stmt(*c.otherwise);
        break;
      }
      case StmtKind::While: {
        auto& c = s.as<WhileStmt>();
        line("While", s.range) << '\n';
        Indent in(depth_);
        expr(*c.cond);
        stmt(*c.body);
        if (c.otherwise) stmt(*c.otherwise);
        break;
      }
      case StmtKind::ForEach: {
        auto& c = s.as<ForEachStmt>();
        line("ForEach", s.range) << ' ' << c.var.name << ": " << c.robot_type.name << '\n';
        Indent in(depth_);
        stmt(*c.body);
        break;
      }
      case StmtKind::Check: {
        line("Check", s.range) << '\n';
        Indent in(depth_);
        expr(*s.as<CheckStmt>().cond);
        break;
      }
      case StmtKind::Call: {
        line("CallStmt", s.range) << '\n';
        Indent in(depth_);
        expr(*s.as<CallStmt>().call);
        break;
      }
      case StmtKind::Assign: {
        auto& a = s.as<AssignStmt>();
        line("Assign", s.range) << '\n';
        Indent in(depth_);
        expr(*a.target);
        expr(*a.value);
        break;
      }
    }
    doc(s.doc);
  }

  void expr(const Expr& e) {
    switch (e.kind) {
      case ExprKind::Int:
        line("Int", e.range) << ' ' << e.as<IntLit>().value << '\n';
        break;
      case ExprKind::Float:
        line("Float", e.range) << ' ' << e.as<FloatLit>().spelling << '\n';
        break;
      case ExprKind::Duration:
        line("Duration", e.range) << ' ' << e.as<DurationLit>().nanoseconds << "ns\n";
        break;
      case ExprKind::String:
        line("String", e.range) << " \"" << escape(e.as<StringLit>().value) << "\"\n";
        break;
      case ExprKind::Bool:
        line("Bool", e.range) << (e.as<BoolLit>().value ? " true" : " false") << '\n';
        break;
      case ExprKind::Name:
        line("Name", e.range) << ' ' << e.as<NameExpr>().name << '\n';
        break;
      case ExprKind::Member: {
        auto& m = e.as<MemberExpr>();
        line("Member", e.range) << " ." << m.member.name << '\n';
        Indent in(depth_);
        expr(*m.base);
        break;
      }
      case ExprKind::Index: {
        auto& i = e.as<IndexExpr>();
        line("Index", e.range) << '\n';
        Indent in(depth_);
        expr(*i.base);
        expr(*i.index);
        break;
      }
      case ExprKind::Call: {
        auto& c = e.as<CallExpr>();
        line("Call", e.range) << '\n';
        Indent in(depth_);
        expr(*c.callee);
        args(c.args);
        break;
      }
      case ExprKind::Unary: {
        auto& u = e.as<UnaryExpr>();
        line("Unary", e.range) << ' ' << spelling(u.op) << '\n';
        Indent in(depth_);
        expr(*u.operand);
        break;
      }
      case ExprKind::Binary: {
        auto& b = e.as<BinaryExpr>();
        line("Binary", e.range) << ' ' << spelling(b.op) << '\n';
        Indent in(depth_);
        expr(*b.lhs);
        expr(*b.rhs);
        break;
      }
      case ExprKind::Array: {
        line("Array", e.range) << '\n';
        Indent in(depth_);
        for (const ExprPtr& el : e.as<ArrayLit>().elements) expr(*el);
        break;
      }
      case ExprKind::Error:
        line("Error", e.range) << '\n';
        break;
    }
  }

  std::ostream& out_;
  int depth_ = 0;
};

}  // namespace

void printAst(std::ostream& out, const ast::Module& module, const SourceManager& sources) {
  std::string path = module.file < sources.size() ? sources.file(module.file).path() : "?";
  AstPrinter(out).module(module, path);
}

}  // namespace canopy
