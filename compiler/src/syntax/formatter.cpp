#include "canopy/compiler/syntax/formatter.h"

#include <algorithm>
#include <limits>

namespace canopy {
namespace {

using namespace ast;

constexpr std::size_t kMaxWidth = 100;
constexpr SourcePos kEndOfFile{std::numeric_limits<std::uint32_t>::max(),
                               std::numeric_limits<std::uint32_t>::max()};

std::string quote(const std::string& value) {
  std::string out = "\"";
  for (char c : value) {
    switch (c) {
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '"':
        out += "\\\"";
        break;
      case '\0':
        out += "\\0";
        break;
      default:
        out += c;
    }
  }
  return out + '"';
}

std::string typeRef(const TypeRef& t) {
  std::string s = t.name.name;
  for (int i = 0; i < t.array_depth; ++i) s += "[]";
  return s;
}

/// Prints one module. Output is appended line by line to `out_`; comments are
/// taken from `module.comments` by position and each is printed exactly once
/// (`used_`).
///
/// Every line-level construct (declaration, fleet member, setting, statement,
/// element of a broken array) is an "item": first the unused comments before
/// it (own lines, blank lines kept), then the comments inside its one-line
/// header (hoisted above it), then the item, then comments that followed it
/// on its last source line (trailing).
class Formatter {
 public:
  explicit Formatter(const Module& module)
      : comments_(module.comments), used_(module.comments.size(), false) {
    for (const DeclPtr& d : module.decls) collectArrays(*d);
  }

  std::string run(const Module& module) {
    const Decl* previous = nullptr;
    for (std::size_t i = 0; i < module.decls.size(); ++i) {
      const Decl& d = *module.decls[i];
      // Consecutive imports are a group; every other declaration stands apart.
      force_blank_ =
          previous && !(previous->kind == DeclKind::Import && d.kind == DeclKind::Import);
      SourcePos limit = i + 1 < module.decls.size() ? module.decls[i + 1]->range.begin : kEndOfFile;
      decl(d, limit);
      previous = &d;
    }
    force_blank_ = false;
    leading(kEndOfFile);
    return std::move(out_);
  }

 private:
  // ------------------------------------------------------------ comments

  bool inArray(const Comment& c) const {
    return std::any_of(arrays_.begin(), arrays_.end(), [&](const SourceRange& r) {
      return r.begin <= c.range.begin && c.range.begin < r.end;
    });
  }

  std::size_t firstAt(SourcePos pos) const {
    auto it = std::lower_bound(comments_.begin(), comments_.end(), pos,
                               [](const Comment& c, SourcePos p) { return c.range.begin < p; });
    return static_cast<std::size_t>(it - comments_.begin());
  }

  bool hasUnusedCommentIn(const SourceRange& r) const {
    for (std::size_t i = firstAt(r.begin); i < comments_.size() && comments_[i].range.begin < r.end;
         ++i) {
      if (!used_[i]) return true;
    }
    return false;
  }

  /// A blank line before an own-line item that started on `line`, where the
  /// source had one (at most one, never at the start of a block).
  void separate(std::uint32_t line) {
    if (!at_start_ && (force_blank_ || line > last_line_ + 1)) out_ += '\n';
    at_start_ = false;
    force_blank_ = false;
  }

  void indent() { out_.append(indent_ * 2, ' '); }

  void ownLine(std::size_t i) {
    indent();
    out_ += comments_[i].text;
    out_ += '\n';
    used_[i] = true;
  }

  /// Every unused comment before `pos`, each on its own line.
  void leading(SourcePos pos) {
    for (std::size_t i = next_; i < comments_.size() && comments_[i].range.begin < pos; ++i) {
      if (used_[i]) continue;
      separate(comments_[i].range.begin.line);
      ownLine(i);
      last_line_ = std::max(last_line_, comments_[i].range.end.line);
    }
    while (next_ < comments_.size() && used_[next_]) ++next_;
  }

  /// The comments inside an item's header, which is printed on one line:
  /// they go above it. Comments inside array literals stay for the array.
  void hoist(SourcePos from, SourcePos to) {
    for (std::size_t i = firstAt(from); i < comments_.size() && comments_[i].range.begin < to;
         ++i) {
      if (!used_[i] && !inArray(comments_[i])) ownLine(i);
    }
  }

  /// Comments after `after` on source line `line` and before `limit` (the
  /// next item), appended to the current output line.
  void trailing(SourcePos after, std::uint32_t line, SourcePos limit) {
    for (std::size_t i = firstAt(after); i < comments_.size() && comments_[i].range.begin < limit;
         ++i) {
      const Comment& c = comments_[i];
      if (used_[i] || c.range.begin.line != line) continue;
      out_ += ' ';
      out_ += c.text;
      used_[i] = true;
      last_line_ = std::max(last_line_, c.range.end.line);
    }
  }

  /// Starts the line of an item spanning `r` whose one-line header ends at
  /// `headerEnd`.
  void beginItem(const SourceRange& r, SourcePos header_end) {
    leading(r.begin);
    separate(r.begin.line);
    hoist(r.begin, header_end);
    indent();
  }

  /// Ends the line of an item spanning `r`; `limit` is where the next one starts.
  void endItem(const SourceRange& r, SourcePos limit) {
    trailing(r.end, r.end.line, limit);
    out_ += '\n';
    last_line_ = std::max(last_line_, r.end.line);
  }

  /// After an opening bracket that was on source line `line`: comments on
  /// that line stay after it; the contents start a fresh run of items.
  void open(SourcePos at, SourcePos first_item) {
    trailing(at, at.line, first_item);
    out_ += '\n';
    ++indent_;
    at_start_ = true;
    last_line_ = at.line;
  }
  /// Before the closing bracket ending at `end`: the rest of the contents'
  /// comments stay inside.
  void close(SourcePos end, const char* bracket) {
    leading(end);
    --indent_;
    indent();
    out_ += bracket;
    at_start_ = false;
    last_line_ = end.line;
  }

  std::size_t column() const {
    std::size_t line_start = out_.rfind('\n');
    return line_start == std::string::npos ? out_.size() : out_.size() - line_start - 1;
  }

  // ------------------------------------------------------- array ranges

  void collectArrays(const Expr& e) {
    switch (e.kind) {
      case ExprKind::Array:
        arrays_.push_back(e.range);
        for (const ExprPtr& x : e.as<ArrayLit>().elements) collectArrays(*x);
        break;
      case ExprKind::Member:
        collectArrays(*e.as<MemberExpr>().base);
        break;
      case ExprKind::Index:
        collectArrays(*e.as<IndexExpr>().base);
        collectArrays(*e.as<IndexExpr>().index);
        break;
      case ExprKind::Call:
        collectArrays(*e.as<CallExpr>().callee);
        collectArrays(e.as<CallExpr>().args);
        break;
      case ExprKind::Unary:
        collectArrays(*e.as<UnaryExpr>().operand);
        break;
      case ExprKind::Binary:
        collectArrays(*e.as<BinaryExpr>().lhs);
        collectArrays(*e.as<BinaryExpr>().rhs);
        break;
      default:
        break;
    }
  }
  void collectArrays(const std::vector<Arg>& args) {
    for (const Arg& a : args) collectArrays(*a.value);
  }
  void collectArrays(const std::vector<Port>& ports) {
    for (const Port& p : ports) {
      if (p.default_value) collectArrays(*p.default_value);
    }
  }
  void collectArrays(const Stmt& s) {
    switch (s.kind) {
      case StmtKind::Block:
        for (const StmtPtr& x : s.as<Block>().stmts) collectArrays(*x);
        break;
      case StmtKind::LocalVar:
        if (s.as<LocalVarStmt>().var.init) collectArrays(*s.as<LocalVarStmt>().var.init);
        break;
      case StmtKind::Composite:
        collectArrays(s.as<CompositeStmt>().args);
        collectArrays(*s.as<CompositeStmt>().body);
        break;
      case StmtKind::Decorator:
        collectArrays(s.as<DecoratorStmt>().args);
        collectArrays(*s.as<DecoratorStmt>().body);
        break;
      case StmtKind::If: {
        auto& i = s.as<IfStmt>();
        collectArrays(*i.cond);
        collectArrays(*i.then);
        if (i.otherwise) collectArrays(*i.otherwise);
        break;
      }
      case StmtKind::While: {
        auto& w = s.as<WhileStmt>();
        collectArrays(*w.cond);
        collectArrays(*w.body);
        if (w.otherwise) collectArrays(*w.otherwise);
        break;
      }
      case StmtKind::ForEach:
        collectArrays(*s.as<ForEachStmt>().body);
        break;
      case StmtKind::Check:
        collectArrays(*s.as<CheckStmt>().cond);
        break;
      case StmtKind::Call:
        collectArrays(*s.as<CallStmt>().call);
        break;
      case StmtKind::Assign:
        collectArrays(*s.as<AssignStmt>().target);
        collectArrays(*s.as<AssignStmt>().value);
        break;
    }
  }
  void collectArrays(const Decl& d) {
    switch (d.kind) {
      case DeclKind::Fleet:
        for (const FleetMember& m : d.as<FleetDecl>().members) {
          for (const Setting& s : m.settings) collectArrays(*s.value);
        }
        break;
      case DeclKind::Const:
        collectArrays(*d.as<ConstDecl>().var.init);
        break;
      case DeclKind::Var:
        if (d.as<GlobalVarDecl>().var.init) collectArrays(*d.as<GlobalVarDecl>().var.init);
        break;
      case DeclKind::Action:
        collectArrays(d.as<ActionDecl>().ports);
        break;
      case DeclKind::Tree:
        collectArrays(d.as<TreeDecl>().params);
        collectArrays(*d.as<TreeDecl>().body);
        break;
      default:
        break;
    }
  }

  // -------------------------------------------------------- declarations

  void decl(const Decl& d, SourcePos limit) {
    SourcePos header_end = d.range.end;
    if (d.kind == DeclKind::Tree) header_end = d.as<TreeDecl>().body->range.begin;
    if (d.kind == DeclKind::Fleet) header_end = d.range.begin;
    beginItem(d.range, header_end);
    switch (d.kind) {
      case DeclKind::Import: {
        auto& i = d.as<ImportDecl>();
        out_ += "import " + (i.is_file ? quote(i.target) : i.target) + ';';
        break;
      }
      case DeclKind::Fleet:
        fleet(d.as<FleetDecl>());
        break;
      case DeclKind::Type:
        out_ += "type " + d.as<TypeDecl>().name.name + ';';
        break;
      case DeclKind::Const:
        var("const ", d.as<ConstDecl>().var);
        break;
      case DeclKind::Var:
        var("var ", d.as<GlobalVarDecl>().var);
        break;
      case DeclKind::Action: {
        auto& a = d.as<ActionDecl>();
        out_ += (a.is_condition ? "condition " : "action ") + a.name.name;
        ports(a.ports);
        placement(a.placement);
        out_ += ';';
        break;
      }
      case DeclKind::Tree: {
        auto& t = d.as<TreeDecl>();
        out_ += "tree " + t.name.name;
        ports(t.params);
        placement(t.placement);
        out_ += ' ';
        block(*t.body);
        break;
      }
    }
    endItem(d.range, limit);
  }

  void var(const char* keyword, const VarDecl& v) {
    out_ += keyword + v.name.name + ": " + typeRef(v.type);
    if (v.init) {
      out_ += " = ";
      expr(*v.init);
    }
    out_ += ';';
  }

  void ports(const std::vector<Port>& list) {
    out_ += '(';
    for (std::size_t i = 0; i < list.size(); ++i) {
      const Port& p = list[i];
      if (i > 0) out_ += ", ";
      if (p.dir == PortDir::Out)
        out_ += "out ";
      else if (p.explicit_dir)
        out_ += "in ";
      out_ += p.name.name + ": " + typeRef(p.type);
      if (p.default_value) {
        out_ += " = ";
        expr(*p.default_value);
      }
    }
    out_ += ')';
  }

  void placement(const Placement& p) {
    switch (p.kind) {
      case PlacementKind::Unspecified:
        break;
      case PlacementKind::Planner:
        out_ += " on planner";
        break;
      case PlacementKind::AnyRobot:
        out_ += " on robot";
        break;
      case PlacementKind::RobotType:
        out_ += " on " + p.robot_type.name;
        break;
    }
  }

  void fleet(const FleetDecl& f) {
    out_ += "fleet ";
    if (f.members.empty() && !hasUnusedCommentIn(f.range)) {
      out_ += "{}";
      return;
    }
    out_ += '{';
    open(f.range.begin, f.members.empty() ? f.range.end : f.members.front().range.begin);
    for (std::size_t i = 0; i < f.members.size(); ++i) {
      member(f.members[i], i + 1 < f.members.size() ? f.members[i + 1].range.begin : f.range.end);
    }
    close(f.range.end, "}");
  }

  void member(const FleetMember& m, SourcePos limit) {
    beginItem(m.range, m.settings.empty() ? m.range.end : m.settings.front().range.begin);
    const Ident* head = &m.robot_type;
    switch (m.kind) {
      case FleetMemberKind::Planner:
        out_ += "planner " + m.names.front().name;
        head = &m.names.front();
        break;
      case FleetMemberKind::RobotType:
        out_ += "robot type " + m.names.front().name;
        head = &m.names.front();
        break;
      case FleetMemberKind::Robots:
        out_ += "robot ";
        for (std::size_t i = 0; i < m.names.size(); ++i)
          out_ += (i > 0 ? ", " : "") + m.names[i].name;
        out_ += ": " + m.robot_type.name;
        break;
      case FleetMemberKind::OpenRobots:
        out_ += "robot *: " + m.robot_type.name;
        break;
    }
    settings(m, head->range.end);
    endItem(m.range, limit);
  }

  /// `{ tick = 100ms; }` on the member's line when it fits and holds no
  /// comment; otherwise one setting per line.
  void settings(const FleetMember& m, SourcePos head_end) {
    if (m.settings.empty()) {
      out_ += ';';
      return;
    }
    if (!hasUnusedCommentIn(m.range)) {
      std::string line = " {";
      for (const Setting& s : m.settings) line += ' ' + s.key.name + " = " + flat(*s.value) + ';';
      line += " }";
      if (column() + line.size() <= kMaxWidth) {
        out_ += line;
        return;
      }
    }
    out_ += " {";
    open(head_end, m.settings.front().range.begin);
    for (std::size_t i = 0; i < m.settings.size(); ++i) {
      const Setting& s = m.settings[i];
      beginItem(s.range, s.range.end);
      out_ += s.key.name + " = ";
      expr(*s.value);
      out_ += ';';
      endItem(s.range, i + 1 < m.settings.size() ? m.settings[i + 1].range.begin : m.range.end);
    }
    close(m.range.end, "}");
  }

  // ---------------------------------------------------------- statements

  /// Where the part of `s` printed on its first line ends: its first block,
  /// or all of it.
  static SourcePos headerEnd(const Stmt& s) {
    switch (s.kind) {
      case StmtKind::Block:
        return s.range.begin;
      case StmtKind::Composite:
        return s.as<CompositeStmt>().body->range.begin;
      case StmtKind::Decorator:
        return headerEnd(*s.as<DecoratorStmt>().body);
      case StmtKind::If:
        return s.as<IfStmt>().then->range.begin;
      case StmtKind::While:
        return s.as<WhileStmt>().body->range.begin;
      case StmtKind::ForEach:
        return s.as<ForEachStmt>().body->range.begin;
      default:
        return s.range.end;
    }
  }

  void block(const Block& b) {
    if (b.stmts.empty() && !hasUnusedCommentIn(b.range)) {
      out_ += "{}";
      return;
    }
    out_ += '{';
    open(b.range.begin, b.stmts.empty() ? b.range.end : b.stmts.front()->range.begin);
    for (std::size_t i = 0; i < b.stmts.size(); ++i) {
      stmt(*b.stmts[i], i + 1 < b.stmts.size() ? b.stmts[i + 1]->range.begin : b.range.end);
    }
    close(b.range.end, "}");
  }

  void stmt(const Stmt& s, SourcePos limit) {
    beginItem(s.range, headerEnd(s));
    stmtText(s);
    endItem(s.range, limit);
  }

  void stmtText(const Stmt& s) {
    switch (s.kind) {
      case StmtKind::Block:
        block(s.as<Block>());
        break;
      case StmtKind::LocalVar:
        var("var ", s.as<LocalVarStmt>().var);
        break;
      case StmtKind::Composite: {
        auto& c = s.as<CompositeStmt>();
        out_ += spelling(c.composite);
        if (!c.args.empty()) args(c.args);
        out_ += ' ';
        block(*c.body);
        break;
      }
      case StmtKind::Decorator: {
        auto& d = s.as<DecoratorStmt>();
        out_ += spelling(d.decorator);
        if (!d.args.empty()) args(d.args);
        out_ += ' ';
        stmtText(*d.body);
        break;
      }
      case StmtKind::If:
        ifChain(s.as<IfStmt>());
        break;
      case StmtKind::While: {
        auto& w = s.as<WhileStmt>();
        out_ += "while ";
        expr(*w.cond);
        out_ += ' ';
        block(*w.body);
        if (w.otherwise) {
          out_ += " else ";
          block(*w.otherwise);
        }
        break;
      }
      case StmtKind::ForEach: {
        auto& f = s.as<ForEachStmt>();
        out_ += "for each " + f.var.name + ": " + f.robot_type.name + ' ';
        block(*f.body);
        break;
      }
      case StmtKind::Check:
        out_ += "check ";
        expr(*s.as<CheckStmt>().cond);
        out_ += ';';
        break;
      case StmtKind::Call:
        expr(*s.as<CallStmt>().call);
        out_ += ';';
        break;
      case StmtKind::Assign:
        expr(*s.as<AssignStmt>().target);
        out_ += " = ";
        expr(*s.as<AssignStmt>().value);
        out_ += ';';
        break;
    }
  }

  void ifChain(const IfStmt& first) {
    const IfStmt* branch = &first;
    out_ += "if ";
    while (true) {
      expr(*branch->cond);
      out_ += ' ';
      block(*branch->then);
      if (!branch->otherwise) return;
      if (branch->otherwise->kind != StmtKind::If) {
        out_ += " else ";
        stmtText(*branch->otherwise);
        return;
      }
      branch = &branch->otherwise->as<IfStmt>();
      out_ += " else if ";
    }
  }

  // --------------------------------------------------------- expressions

  void args(const std::vector<Arg>& list) {
    out_ += '(';
    for (std::size_t i = 0; i < list.size(); ++i) {
      const Arg& a = list[i];
      if (i > 0) out_ += ", ";
      if (a.name) out_ += a.name->name + (a.output ? " -> " : " = ");
      expr(*a.value);
    }
    out_ += ')';
  }

  /// Parenthesised when `e` binds looser than its position allows.
  void operand(const Expr& e, bool parens) {
    if (parens) out_ += '(';
    expr(e);
    if (parens) out_ += ')';
  }
  static bool isOperator(const Expr& e) {
    return e.kind == ExprKind::Unary || e.kind == ExprKind::Binary;
  }

  void expr(const Expr& e) {
    switch (e.kind) {
      case ExprKind::Int:
        out_ += std::to_string(e.as<IntLit>().value);
        break;
      case ExprKind::Float:
        out_ += e.as<FloatLit>().spelling;
        break;
      case ExprKind::Duration:
        out_ += e.as<DurationLit>().spelling;
        break;
      case ExprKind::String:
        out_ += quote(e.as<StringLit>().value);
        break;
      case ExprKind::Bool:
        out_ += e.as<BoolLit>().value ? "true" : "false";
        break;
      case ExprKind::Name:
        out_ += e.as<NameExpr>().name;
        break;
      case ExprKind::Member:
        operand(*e.as<MemberExpr>().base, isOperator(*e.as<MemberExpr>().base));
        out_ += '.' + e.as<MemberExpr>().member.name;
        break;
      case ExprKind::Index:
        operand(*e.as<IndexExpr>().base, isOperator(*e.as<IndexExpr>().base));
        out_ += '[';
        expr(*e.as<IndexExpr>().index);
        out_ += ']';
        break;
      case ExprKind::Call:
        operand(*e.as<CallExpr>().callee, isOperator(*e.as<CallExpr>().callee));
        args(e.as<CallExpr>().args);
        break;
      case ExprKind::Unary: {
        auto& u = e.as<UnaryExpr>();
        out_ += spelling(u.op);
        operand(*u.operand, u.operand->kind == ExprKind::Binary);
        break;
      }
      case ExprKind::Binary: {
        // Left-associative: a right operand of equal strength needs parentheses.
        auto& b = e.as<BinaryExpr>();
        int p = precedence(b.op);
        auto strength = [](const Expr& x) {
          return x.kind == ExprKind::Binary ? precedence(x.as<BinaryExpr>().op)
                                            : std::numeric_limits<int>::max();
        };
        operand(*b.lhs, strength(*b.lhs) < p);
        out_ += ' ';
        out_ += spelling(b.op);
        out_ += ' ';
        operand(*b.rhs, strength(*b.rhs) <= p);
        break;
      }
      case ExprKind::Array:
        array(e.as<ArrayLit>());
        break;
      case ExprKind::Error:
        break;
    }
  }

  /// `e` on one line, whatever its width, touching no comments.
  std::string flat(const Expr& e) {
    std::string saved = std::move(out_);
    out_.clear();
    bool was_flat = flat_;
    flat_ = true;
    expr(e);
    flat_ = was_flat;
    std::swap(saved, out_);
    return saved;
  }

  /// On one line when it fits and holds no comment; otherwise one element
  /// per line with a trailing comma.
  void array(const ArrayLit& a) {
    if (flat_ || !hasUnusedCommentIn(a.range)) {
      std::string line = "[";
      for (std::size_t i = 0; i < a.elements.size(); ++i) {
        if (i > 0) line += ", ";
        line += flat(*a.elements[i]);
      }
      line += ']';
      // +1 for what closes the line after it: `;`, `,` or `)`.
      if (flat_ || column() + line.size() + 1 <= kMaxWidth) {
        out_ += line;
        return;
      }
    }
    out_ += '[';
    open(a.range.begin, a.elements.empty() ? a.range.end : a.elements.front()->range.begin);
    for (std::size_t i = 0; i < a.elements.size(); ++i) {
      const Expr& x = *a.elements[i];
      beginItem(x.range, x.range.end);
      expr(x);
      out_ += ',';
      endItem(x.range, i + 1 < a.elements.size() ? a.elements[i + 1]->range.begin : a.range.end);
    }
    close(a.range.end, "]");
  }

  const std::vector<Comment>& comments_;
  std::vector<bool> used_;
  std::vector<SourceRange> arrays_;
  std::size_t next_ = 0;  ///< every comment before this one is used
  std::string out_;
  std::size_t indent_ = 0;
  bool at_start_ = true;         ///< nothing printed yet in the current block
  bool force_blank_ = false;     ///< the next item starts a new declaration
  bool flat_ = false;            ///< printing a one-line candidate
  std::uint32_t last_line_ = 0;  ///< source line where the last printed thing ended
};

}  // namespace

std::string formatModule(const Module& module) {
  return Formatter(module).run(module);
}

std::vector<std::string> commentTexts(const Module& module) {
  std::vector<std::string> texts;
  texts.reserve(module.comments.size());
  for (const Comment& c : module.comments) texts.push_back(c.text);
  std::sort(texts.begin(), texts.end());
  return texts;
}

}  // namespace canopy
