#include "canopy/compiler/emit/btcpp_xml.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>

#include "canopy/compiler/emit/split_printer.h"
#include "canopy/compiler/sema/constant_folding.h"
#include "canopy/format/xml.h"

namespace canopy::btcpp {

using format::xmlEscape;

namespace {

using split::IrNodeKind;
using split::Node;
using split::NodePtr;
using split::PortBinding;
using split::SplitProgram;

// ------------------------------------------------------------ constant folding

/// Constants are folded by the compiler's one folder, so the export writes the value the
/// bundle computes (sema/constant_folding.h).
using Value = Constant;

std::optional<Value> fold(const ast::Expr& e) {
  return foldConstant(e);
}

// ------------------------------------------------------- printing constants

std::string floatText(const Value& v) {
  if (!v.text.empty()) return v.text;
  std::string s = fmt::format("{}", v.real);
  if (s.find_first_of(".eEni") == std::string::npos) s += ".0";
  return s;
}

/// Milliseconds, BT.CPP's unit for every duration port.
std::string millisecondsText(std::int64_t ns) {
  if (ns % 1000000 == 0) return fmt::format("{}", ns / 1000000);
  return fmt::format("{}", static_cast<double>(ns) / 1e6);
}

std::string scalarText(const Value& v) {
  switch (v.kind) {
    case Value::Kind::Int:
      return fmt::format("{}", v.integer);
    case Value::Kind::Float:
      return floatText(v);
    case Value::Kind::Bool:
      return v.flag ? "true" : "false";
    case Value::Kind::Duration:
      return millisecondsText(v.integer);
    default:
      return v.text;
  }
}

std::string jsonText(const Value& v) {
  switch (v.kind) {
    case Value::Kind::String:
    case Value::Kind::Robot: {
      std::string out = "\"";
      for (char c : v.text) {
        if (c == '"' || c == '\\') out += '\\';
        out += c;
      }
      return out + "\"";
    }
    case Value::Kind::Pose:
      return fmt::format("{{\"x\":{},\"y\":{},\"yaw\":{}}}", floatText(v.items[0]),
                         floatText(v.items[1]), floatText(v.items[2]));
    case Value::Kind::Array: {
      std::string out = "[";
      for (std::size_t i = 0; i < v.items.size(); ++i) out += (i ? "," : "") + jsonText(v.items[i]);
      return out + "]";
    }
    default:
      return scalarText(v);
  }
}

/// The string BT.CPP's convertFromString turns into the value.
std::string portLiteral(const Value& v) {
  if (v.kind == Value::Kind::Pose) {
    return fmt::format("{};{};{}", floatText(v.items[0]), floatText(v.items[1]),
                       floatText(v.items[2]));
  }
  if (v.kind != Value::Kind::Array) return scalarText(v);
  bool scalars = true;
  for (const Value& item : v.items) {
    scalars &= item.kind != Value::Kind::Array && item.kind != Value::Kind::Pose &&
               item.kind != Value::Kind::String;
  }
  if (!scalars) return "json:" + jsonText(v);
  std::string out;
  for (std::size_t i = 0; i < v.items.size(); ++i) out += (i ? ";" : "") + scalarText(v.items[i]);
  return out;
}

std::string durationSource(std::int64_t ns) {
  if (ns != 0 && ns % 1000000000 == 0) return fmt::format("{}s", ns / 1000000000);
  if (ns % 1000000 == 0) return fmt::format("{}ms", ns / 1000000);
  if (ns % 1000 == 0) return fmt::format("{}us", ns / 1000);
  return fmt::format("{}ns", ns);
}

/// The value in canopy's own syntax, for CanopyScript.
std::string canopyLiteral(const Value& v) {
  switch (v.kind) {
    case Value::Kind::Duration:
      return durationSource(v.integer);
    case Value::Kind::String:
    case Value::Kind::Robot:
      return jsonText(v);
    case Value::Kind::Pose:
      return fmt::format("Pose2D({}, {}, {})", floatText(v.items[0]), floatText(v.items[1]),
                         floatText(v.items[2]));
    case Value::Kind::Array: {
      std::string out = "[";
      for (std::size_t i = 0; i < v.items.size(); ++i)
        out += (i ? ", " : "") + canopyLiteral(v.items[i]);
      return out + "]";
    }
    default:
      return scalarText(v);
  }
}

/// The value in BT.CPP's script syntax, or why it has none.
std::optional<std::string> scriptLiteral(const Value& v, std::string& why) {
  switch (v.kind) {
    case Value::Kind::String:
    case Value::Kind::Robot:
      if (v.text.find('\'') != std::string::npos) {
        why = "BT.CPP script strings cannot contain a single quote";
        return std::nullopt;
      }
      return "'" + v.text + "'";
    case Value::Kind::Pose:
      why = "BT.CPP script has no Pose2D values";
      return std::nullopt;
    case Value::Kind::Array:
      why = "BT.CPP script has no arrays";
      return std::nullopt;
    default:
      return scalarText(v);
  }
}

// ------------------------------------------------------------------ the XML

/// An element, or a comment when `tag` is empty.
struct Element {
  std::string tag;
  std::vector<std::pair<std::string, std::string>> attributes;
  std::vector<Element> children;
  std::string text;  ///< element text, or the comment

  Element& set(std::string name, std::string value) {
    attributes.emplace_back(std::move(name), std::move(value));
    return *this;
  }
};

Element comment(std::string text) {
  return Element{{}, {}, {}, std::move(text)};
}

/// `--` may not appear inside an XML comment.
std::string commentSafe(std::string text) {
  for (std::size_t i = text.find("--"); i != std::string::npos; i = text.find("--", i)) {
    text.replace(i, 2, "- -");
  }
  if (!text.empty() && text.back() == '-') text += ' ';
  return text;
}

void print(std::string& out, const Element& e, int depth) {
  std::string indent(static_cast<std::size_t>(depth) * 2, ' ');
  if (e.tag.empty()) {
    out += indent + "<!-- " + commentSafe(e.text) + " -->\n";
    return;
  }
  out += indent + "<" + e.tag;
  for (const auto& [name, value] : e.attributes)
    out += " " + name + "=\"" + xmlEscape(value) + "\"";
  if (e.children.empty() && e.text.empty()) {
    out += "/>\n";
    return;
  }
  if (e.children.empty()) {
    out += ">" + xmlEscape(e.text) + "</" + e.tag + ">\n";
    return;
  }
  out += ">\n";
  for (const Element& c : e.children) print(out, c, depth + 1);
  out += indent + "</" + e.tag + ">\n";
}

/// Doc comments as one line: attribute values and model text stay readable.
std::string oneLine(const std::string& doc) {
  std::string out;
  bool space = false;
  for (char c : doc) {
    if (c == '\n' || c == ' ' || c == '\t' || c == '\r') {
      space = !out.empty();
      continue;
    }
    if (space) out += ' ';
    space = false;
    out += c;
  }
  return out;
}

// ------------------------------------------------------------ the node model

struct ModelPort {
  bool output = false;
  std::string name, type, default_value, description;
};
struct ModelNode {
  std::string category;  ///< Action, Condition, Control, Decorator, SubTree
  std::string description;
  std::vector<ModelPort> ports;
};

std::string cppType(const Type& t) {
  std::string base;
  switch (t.kind) {
    case TypeKind::Bool:
      base = "bool";
      break;
    case TypeKind::Int:
      base = "int64_t";
      break;
    case TypeKind::Float:
      base = "double";
      break;
    case TypeKind::String:
    case TypeKind::Robot:
      base = "std::string";
      break;
    case TypeKind::Duration:
      base = "std::chrono::milliseconds";
      break;
    case TypeKind::Pose2D:
      base = "canopy::Pose2D";
      break;
    case TypeKind::Opaque:
      base = "canopy::" + t.name;
      break;
    default:
      base = "BT::Any";
      break;
  }
  for (std::uint8_t i = 0; i < t.array_depth; ++i) base = "std::vector<" + base + ">";
  return base;
}

const char* const kScriptNote =
    "CanopyScript and CanopyCondition evaluate a canopy expression (docs/language.md) over the "
    "blackboard entries it names, for what BT.CPP's script cannot express; register them from "
    "canopy's runtime";

// ----------------------------------------------------------- the exporter

/// Where a node's names live.
struct Scope {
  std::uint32_t own_instance = UINT32_MAX;  ///< the instance this BehaviorTree's blackboard holds
  int server = -1;                          ///< the enclosing server's channel, if any
  bool root_tree = true;                    ///< emitting the host's main tree (its root blackboard)
};

/// Nodes that compute arguments before a call and store outputs after it.
struct Steps {
  std::vector<Element> before, after;
};

class HostExporter {
 public:
  HostExporter(const SplitProgram& program, split::HostId host) : program_(program), host_(host) {}

  std::string run(const Node& root) {
    const split::Host& h = program_.hosts.at(host_);
    std::string main_id = "T_" + h.name;
    Scope scope;
    scope.own_instance = h.kind == split::HostKind::Planner ? root.instance : UINT32_MAX;
    Element body = withLocals(emit(root, scope), scope.own_instance, scope);
    if (h.kind == split::HostKind::Planner) body = withGlobals(std::move(body), root, scope);
    Element main_tree{"BehaviorTree", {{"ID", main_id}}, {std::move(body)}, {}};

    std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    // BT.CPP has no tick period in its XML: the comment carries it.
    print(out,
          comment(fmt::format("canopy: host {} ({}, tick {}), BehaviorTree.CPP v4 (emit stage "
                              "btcpp-xml)",
                              h.name, hostKindText(h), split::tickText(h.tick_nanoseconds))),
          0);
    for (const std::string& note : notes_) print(out, comment(note), 0);
    out += "<root BTCPP_format=\"4\" main_tree_to_execute=\"" + xmlEscape(main_id) + "\">\n";
    print(out, main_tree, 1);
    for (const Subtree& s : subtrees_) print(out, s.tree, 1);
    print(out, modelElement(), 1);
    out += "</root>\n";
    return out;
  }

 private:
  struct Subtree {
    std::string tree_name, id, text;
    Element tree;
  };

  static std::string hostKindText(const split::Host& h) {
    switch (h.kind) {
      case split::HostKind::Planner:
        return "planner";
      case split::HostKind::Robot:
        return "robot " + h.robot_type;
      case split::HostKind::EachRobot:
        return "every " + h.robot_type + " robot";
    }
    return {};
  }

  void note(const std::string& text) {
    for (const std::string& n : notes_) {
      if (n == text) return;
    }
    notes_.push_back(text);
  }

  // ---------------------------------------------------------------- names

  static std::string channelEntry(const Scope& scope, const std::string& field) {
    return fmt::format("{}a{}_{}", scope.root_tree ? "" : "@", scope.server + 1, field);
  }

  /// The blackboard key of a variable read or written by a node of `instance`.
  static std::string key(const Symbol& s, std::uint32_t instance, const Scope& scope) {
    if (s.kind == SymbolKind::GlobalVar) {
      return scope.server >= 0 ? channelEntry(scope, s.name) : "@" + s.name;
    }
    if (instance != scope.own_instance && scope.server >= 0) return channelEntry(scope, s.name);
    return s.name;
  }

  static bool isVariable(const Symbol* s) {
    return s && (s->kind == SymbolKind::GlobalVar || s->kind == SymbolKind::LocalVar ||
                 s->kind == SymbolKind::Param || s->kind == SymbolKind::LoopRobot);
  }

  // ---------------------------------------------------------- expressions

  struct Context {
    std::uint32_t instance;
    const Scope& scope;
  };

  /// BT.CPP script text, or nullopt with `why` saying what it lacks.
  static std::optional<std::string> script(const ast::Expr& e, const Context& cx,
                                           std::string& why) {
    if (std::optional<Value> v = fold(e)) return scriptLiteral(*v, why);
    using ast::ExprKind;
    switch (e.kind) {
      case ExprKind::Name: {
        const Symbol* s = e.as<ast::NameExpr>().symbol;
        if (isVariable(s)) return key(*s, cx.instance, cx.scope);
        why = "`" + e.as<ast::NameExpr>().name + "` is not a blackboard entry";
        return std::nullopt;
      }
      case ExprKind::Unary: {
        auto& u = e.as<ast::UnaryExpr>();
        std::optional<std::string> operand = script(*u.operand, cx, why);
        if (!operand) return std::nullopt;
        bool simple = u.operand->kind != ExprKind::Binary;
        std::string wrapped = simple ? *operand : "(" + *operand + ")";
        return std::string(u.op == ast::UnaryOp::Not ? "!" : "-") + wrapped;
      }
      case ExprKind::Binary: {
        auto& b = e.as<ast::BinaryExpr>();
        if (b.op == ast::BinaryOp::Mod) {
          why = "BT.CPP script has no `%`";
          return std::nullopt;
        }
        if (b.op == ast::BinaryOp::Div && b.type.kind != TypeKind::Float) {
          why = "BT.CPP script divides in floating point, canopy's `/` of integers truncates";
          return std::nullopt;
        }
        std::optional<std::string> l = script(*b.lhs, cx, why);
        if (!l) return std::nullopt;
        std::optional<std::string> r = script(*b.rhs, cx, why);
        if (!r) return std::nullopt;
        // BT.CPP's script gives `&&` and `||` one precedence: parenthesise
        // every nested operation rather than rely on its table.
        auto operand = [](const ast::Expr& x, const std::string& text) {
          return x.kind == ExprKind::Binary ? "(" + text + ")" : text;
        };
        return operand(*b.lhs, *l) + " " + ast::spelling(b.op) + " " + operand(*b.rhs, *r);
      }
      case ExprKind::Member:
        why = "BT.CPP script has no field access (`p.x`)";
        break;
      case ExprKind::Index:
        why = "BT.CPP script has no array indexing";
        break;
      case ExprKind::Array:
        why = "BT.CPP script has no arrays";
        break;
      case ExprKind::Call:
        why = "BT.CPP script has no `" + split::exprText(*e.as<ast::CallExpr>().callee) + "(...)`";
        break;
      default:
        why = "BT.CPP script cannot express `" + split::exprText(e) + "`";
        break;
    }
    return std::nullopt;
  }

  /// canopy's own syntax over blackboard keys, constants folded.
  static std::string canopy(const ast::Expr& e, const Context& cx, int parent_precedence = 0) {
    if (std::optional<Value> v = fold(e)) return canopyLiteral(*v);
    using ast::ExprKind;
    switch (e.kind) {
      case ExprKind::Name: {
        const Symbol* s = e.as<ast::NameExpr>().symbol;
        return isVariable(s) ? key(*s, cx.instance, cx.scope) : e.as<ast::NameExpr>().name;
      }
      case ExprKind::Member: {
        auto& m = e.as<ast::MemberExpr>();
        return canopy(*m.base, cx, 100) + "." + m.member.name;
      }
      case ExprKind::Index: {
        auto& ix = e.as<ast::IndexExpr>();
        return canopy(*ix.base, cx, 100) + "[" + canopy(*ix.index, cx) + "]";
      }
      case ExprKind::Call: {
        auto& c = e.as<ast::CallExpr>();
        std::string out = split::exprText(*c.callee) + "(";
        for (std::size_t i = 0; i < c.args.size(); ++i) {
          if (i) out += ", ";
          if (c.args[i].name) out += c.args[i].name->name + " = ";
          out += canopy(*c.args[i].value, cx);
        }
        return out + ")";
      }
      case ExprKind::Unary: {
        auto& u = e.as<ast::UnaryExpr>();
        return std::string(ast::spelling(u.op)) + canopy(*u.operand, cx, 99);
      }
      case ExprKind::Binary: {
        auto& b = e.as<ast::BinaryExpr>();
        int p = ast::precedence(b.op);
        std::string out =
            canopy(*b.lhs, cx, p) + " " + ast::spelling(b.op) + " " + canopy(*b.rhs, cx, p + 1);
        return p < parent_precedence ? "(" + out + ")" : out;
      }
      case ExprKind::Array: {
        auto& a = e.as<ast::ArrayLit>();
        std::string out = "[";
        for (std::size_t i = 0; i < a.elements.size(); ++i) {
          out += (i ? ", " : "") + canopy(*a.elements[i], cx);
        }
        return out + "]";
      }
      default:
        return split::exprText(e);
    }
  }

  /// `target := value` as Script when BT.CPP can evaluate it, else as
  /// CanopyScript preceded by a comment that says why not.
  Element assignment(const ast::Expr& target, const ast::Expr& value, const Context& cx) {
    std::string why;
    bool plain_target =
        target.kind == ast::ExprKind::Name && isVariable(target.as<ast::NameExpr>().symbol);
    if (!plain_target) why = "BT.CPP script assigns only whole blackboard entries";
    if (plain_target) {
      if (std::optional<std::string> v = script(value, cx, why)) {
        return Element{"Script", {{"code", canopy(target, cx) + " := " + *v}}, {}, {}};
      }
    }
    return canopyScript(canopy(target, cx) + " := " + canopy(value, cx), why);
  }

  /// The comment inside says what BT.CPP's script lacks.
  Element canopyScript(const std::string& code, const std::string& why) {
    note(kScriptNote);
    useModel("CanopyScript", {"Action",
                              "Evaluates a canopy assignment `entry := expression` on the "
                              "blackboard; always SUCCESS",
                              {{false, "code", "std::string", {}, "canopy assignment"}}});
    return Element{"CanopyScript", {{"code", code}}, {comment(why)}, {}};
  }

  Element condition(const ast::Expr& e, const Context& cx) {
    std::string why;
    if (std::optional<std::string> s = script(e, cx, why)) {
      return Element{"ScriptCondition", {{"code", *s}}, {}, {}};
    }
    note(kScriptNote);
    useModel("CanopyCondition",
             {"Condition",
              "SUCCESS when the canopy boolean expression is true, "
              "else FAILURE",
              {{false, "code", "std::string", {}, "canopy boolean expression"}}});
    return Element{"CanopyCondition", {{"code", canopy(e, cx)}}, {comment(why)}, {}};
  }

  /// A port's value: a literal, `{entry}`, or a temporary computed before.
  std::string input(const ast::Expr& e, const Context& cx, const std::string& temporary,
                    Steps& steps) {
    if (std::optional<Value> v = fold(e)) return portLiteral(*v);
    if (e.kind == ast::ExprKind::Name && isVariable(e.as<ast::NameExpr>().symbol)) {
      return "{" + key(*e.as<ast::NameExpr>().symbol, cx.instance, cx.scope) + "}";
    }
    std::string why;
    if (std::optional<std::string> s = script(e, cx, why)) {
      steps.before.push_back(Element{"Script", {{"code", temporary + " := " + *s}}, {}, {}});
    } else {
      steps.before.push_back(canopyScript(temporary + " := " + canopy(e, cx), why));
    }
    return "{" + temporary + "}";
  }

  std::string output(const ast::Expr& e, const Context& cx, const std::string& temporary,
                     Steps& steps) {
    if (e.kind == ast::ExprKind::Name && isVariable(e.as<ast::NameExpr>().symbol)) {
      return "{" + key(*e.as<ast::NameExpr>().symbol, cx.instance, cx.scope) + "}";
    }
    steps.after.push_back(canopyScript(canopy(e, cx) + " := " + temporary,
                                       "BT.CPP writes outputs only to whole blackboard entries"));
    return "{" + temporary + "}";
  }

  static std::string temporary(const Node& n, const std::string& port) {
    return fmt::format("canopy_{}_{}", n.id, port);
  }

  /// The node, its doc as `_description`, under a Sequence with the steps
  /// that evaluate its arguments if it has any.
  static Element wrap(Element node, Steps steps, const std::string& what, const Node& n) {
    describe(node, n);
    if (steps.before.empty() && steps.after.empty()) return node;
    Element seq{
        "Sequence", {{"_description", "canopy: evaluates the arguments of " + what}}, {}, {}};
    for (Element& e : steps.before) seq.children.push_back(std::move(e));
    seq.children.push_back(std::move(node));
    for (Element& e : steps.after) seq.children.push_back(std::move(e));
    return seq;
  }

  // --------------------------------------------------------------- model

  void useModel(const std::string& id, ModelNode node) { model_.emplace(id, std::move(node)); }

  Element modelElement() const {
    Element out{"TreeNodesModel", {}, {}, {}};
    for (const auto& [id, node] : model_) {
      Element e{node.category, {{"ID", id}}, {}, {}};
      for (const ModelPort& p : node.ports) {
        Element port{
            p.output ? "output_port" : "input_port", {{"name", p.name}}, {}, p.description};
        if (!p.type.empty()) port.set("type", p.type);
        if (!p.default_value.empty()) port.set("default", p.default_value);
        e.children.push_back(std::move(port));
      }
      if (!node.description.empty()) {
        Element meta{"Metadata", {{"description", node.description}}, {}, {}};
        e.children.push_back(Element{"MetadataFields", {}, {std::move(meta)}, {}});
      }
      out.children.push_back(std::move(e));
    }
    return out;
  }

  /// A call's declared ports; a bound argument's checked type names robots,
  /// which the declaration alone cannot tell from opaque types.
  static std::vector<ModelPort> declaredPorts(const std::vector<ast::Port>& ports,
                                              const std::vector<PortBinding>& bound) {
    std::vector<ModelPort> out;
    for (const ast::Port& p : ports) {
      ModelPort m{p.dir == ast::PortDir::Out, p.name.name, {}, {}, {}};
      m.type = portTypeName(p);
      for (const PortBinding& b : bound) {
        if (b.port == p.name.name && b.type.kind == TypeKind::Robot) m.type = cppType(b.type);
      }
      if (p.default_value) {
        if (std::optional<Value> v = fold(*p.default_value)) m.default_value = portLiteral(*v);
      }
      out.push_back(std::move(m));
    }
    return out;
  }

  static std::string portTypeName(const ast::Port& p) {
    static const std::map<std::string, TypeKind> kInds = {
        {"bool", TypeKind::Bool},         {"int", TypeKind::Int},
        {"float", TypeKind::Float},       {"string", TypeKind::String},
        {"duration", TypeKind::Duration}, {"Pose2D", TypeKind::Pose2D}};
    auto it = kInds.find(p.type.name.name);
    Type t =
        it != kInds.end() ? Type::of(it->second) : Type::named(TypeKind::Opaque, p.type.name.name);
    t.array_depth = p.type.array_depth;
    return cppType(t);
  }

  // --------------------------------------------------------------- nodes

  static void describe(Element& e, const Node& n) {
    if (!n.doc.empty()) e.set("_description", oneLine(n.doc));
  }

  static bool mayWrap(IrNodeKind k) {
    return k == IrNodeKind::Composite || k == IrNodeKind::Decorator || k == IrNodeKind::Subtree ||
           k == IrNodeKind::Action || k == IrNodeKind::Condition || k == IrNodeKind::ActionClient;
  }

  Element emit(const Node& n, const Scope& scope) {
    Element e = emitKind(n, scope);
    if (!mayWrap(n.kind)) describe(e, n);  // the others describe the node inside the wrapper
    return e;
  }

  Element children(Element e, const Node& n, const Scope& scope) {
    for (const NodePtr& c : n.children) e.children.push_back(emit(*c, scope));
    return e;
  }

  /// A control node's argument, given by name or positionally.
  static const PortBinding* controlArg(const Node& n, const std::string& name) {
    for (const PortBinding& a : n.args) {
      if (a.port == name) return &a;
    }
    if (n.args.size() == 1 && n.args[0].port.empty()) return &n.args[0];
    return nullptr;
  }

  std::string countArg(const Node& n, const std::string& name, const std::string& fallback,
                       const Scope& scope, Steps& steps) {
    const PortBinding* a = controlArg(n, name);
    if (!a || !a->value) return fallback;
    return input(*a->value, Context{n.instance, scope}, temporary(n, name), steps);
  }

  Element emitComposite(const Node& n, const Scope& scope) {
    using ast::CompositeKind;
    if (n.children.empty()) {
      Element empty{"AlwaysSuccess", {}, {}, {}};
      describe(empty, n);
      return empty;
    }
    Steps steps;
    Element e;
    switch (n.composite) {
      case CompositeKind::Sequence:
        e.tag = "Sequence";
        break;
      case CompositeKind::ReactiveSequence:
        e.tag = "ReactiveSequence";
        break;
      case CompositeKind::MemorySequence:
        e.tag = "SequenceWithMemory";
        break;
      case CompositeKind::Fallback:
        e.tag = "Fallback";
        break;
      case CompositeKind::ReactiveFallback:
        e.tag = "ReactiveFallback";
        break;
      case CompositeKind::Parallel:
        e.tag = "Parallel";
        e.set("success_count", countArg(n, "success", "-1", scope, steps));
        e.set("failure_count", countArg(n, "failure", "1", scope, steps));
        break;
      case CompositeKind::ParallelAll:
        e.tag = "ParallelAll";
        e.set("max_failures", countArg(n, "max_failures", "1", scope, steps));
        break;
      case CompositeKind::Pipeline:
        e.tag = "PipelineSequence";
        useModel("PipelineSequence",
                 {"Control", "Nav2: ticks its children in order, re-ticking the earlier ones", {}});
        break;
      case CompositeKind::RoundRobin:
        // Nav2's RoundRobin stops with FAILURE after its last child unless it wraps around;
        // canopy's round_robin always goes on with the first child.
        e.tag = "RoundRobin";
        e.set("wrap_around", "true");
        useModel("RoundRobin", {"Control",
                                "Nav2: ticks the next child after the last one that failed",
                                {{false, "wrap_around", "bool", "false",
                                  "go on with the first child after the last one fails"}}});
        break;
      case CompositeKind::Recovery:
        e.tag = "RecoveryNode";
        e.set("number_of_retries", countArg(n, "retries", "1", scope, steps));
        useModel("RecoveryNode",
                 {"Control",
                  "Nav2: runs the second child when the first fails, then retries the first",
                  {{false, "number_of_retries", "int", "1", "retries before giving up"}}});
        break;
    }
    std::string what = e.tag;
    e = children(std::move(e), n, scope);
    return wrap(std::move(e), std::move(steps), what, n);
  }

  /// A duration argument in milliseconds.
  std::string msArg(const Node& n, const std::string& name, const Scope& scope, Steps& steps) {
    return countArg(n, name, "0", scope, steps);
  }

  std::string hzArg(const Node& n, const Scope& scope, Steps& steps) {
    const PortBinding* a = controlArg(n, "period");
    if (!a || !a->value) return "10.0";
    if (std::optional<Value> v = fold(*a->value); v && v->integer > 0) {
      return floatText(Value::ofFloat(1e9 / static_cast<double>(v->integer)));
    }
    std::string tmp = temporary(n, "hz");
    Context cx{n.instance, scope};
    steps.before.push_back(canopyScript(tmp + " := 1s / " + canopy(*a->value, cx, 7),
                                        "RateController takes a rate, canopy a period"));
    return "{" + tmp + "}";
  }

  Element emitDecorator(const Node& n, const Scope& scope) {
    using ast::DecoratorKind;
    Steps steps;
    Element e;
    switch (n.decorator) {
      case DecoratorKind::Repeat:
        e.tag = "Repeat";
        e.set("num_cycles", countArg(n, "times", "-1", scope, steps));
        break;
      case DecoratorKind::Retry:
        e.tag = "RetryUntilSuccessful";
        e.set("num_attempts", countArg(n, "times", "-1", scope, steps));
        break;
      case DecoratorKind::Invert:
        e.tag = "Inverter";
        break;
      case DecoratorKind::ForceSuccess:
        e.tag = "ForceSuccess";
        break;
      case DecoratorKind::ForceFailure:
        e.tag = "ForceFailure";
        break;
      case DecoratorKind::Timeout:
        e.tag = "Timeout";
        e.set("msec", msArg(n, "period", scope, steps));
        break;
      case DecoratorKind::Delay:
        e.tag = "Delay";
        e.set("delay_msec", msArg(n, "period", scope, steps));
        break;
      case DecoratorKind::Once:
        e.tag = "RunOnce";
        e.set("then_skip", "true");
        break;
      case DecoratorKind::Throttle:
        e.tag = "RateController";
        e.set("hz", hzArg(n, scope, steps));
        useModel("RateController",
                 {"Decorator",
                  "Nav2: ticks its child at most `hz` times a second (canopy's throttle period)",
                  {{false, "hz", "double", "10.0", "rate in hertz"}}});
        break;
      case DecoratorKind::KeepRunning:
        e.tag = "KeepRunningUntilFailure";
        break;
    }
    std::string what = e.tag;
    e = children(std::move(e), n, scope);
    return wrap(std::move(e), std::move(steps), what, n);
  }

  /// The value bound to a call's port: from the channel on a server, else
  /// the caller's expression.
  std::string callPort(const Node& n, const PortBinding& a, const Scope& scope, Steps& steps) {
    if (n.ports_from_channel >= 0 && a.type.kind != TypeKind::Robot) {
      Scope server = scope;
      server.server = n.ports_from_channel;
      return "{" + channelEntry(server, a.port) + "}";
    }
    Context cx{n.instance, scope};
    return a.output ? output(*a.value, cx, temporary(n, a.port), steps)
                    : input(*a.value, cx, temporary(n, a.port), steps);
  }

  Element emitCall(const Node& n, const Scope& scope) {
    Steps steps;
    // std.core's nodes are BT.CPP built-ins.
    if (n.name == "AlwaysSuccess" || n.name == "AlwaysFailure") {
      return wrap(Element{n.name, {}, {}, {}}, {}, n.name, n);
    }
    const auto& decl = n.target->decl->as<ast::ActionDecl>();
    if (n.name == "Wait" && decl.ports.size() == 1 && decl.ports[0].name.name == "duration") {
      Element e{"Sleep", {}, {}, {}};
      std::string ms = "0";
      if (decl.ports[0].default_value) {
        if (std::optional<Value> v = fold(*decl.ports[0].default_value)) ms = portLiteral(*v);
      }
      for (const PortBinding& a : n.args) ms = callPort(n, a, scope, steps);
      e.set("msec", ms);
      return wrap(std::move(e), std::move(steps), "Sleep", n);
    }
    Element e{n.name, {}, {}, {}};
    for (const PortBinding& a : n.args) {
      if (a.value) e.set(a.port, callPort(n, a, scope, steps));
    }
    useModel(n.name, {n.kind == IrNodeKind::Condition ? "Condition" : "Action", oneLine(decl.doc),
                      declaredPorts(decl.ports, n.args)});
    return wrap(std::move(e), std::move(steps), n.name, n);
  }

  /// Locals with an initial value are set when the tree starts.
  Element withLocals(Element body, std::uint32_t instance, const Scope& scope) {
    if (instance >= program_.instances.size()) return body;
    std::vector<Element> inits;
    for (const ast::LocalVarStmt* l : program_.instances[instance].locals) {
      if (!l->var.init || !l->symbol) continue;
      ast::NameExpr target;
      target.name = l->symbol->name;
      target.symbol = l->symbol;
      inits.push_back(assignment(target, *l->var.init, Context{instance, scope}));
    }
    if (inits.empty()) return body;
    Element seq{"Sequence", {{"_description", "canopy: initialises the tree's variables"}}, {}, {}};
    for (Element& e : inits) seq.children.push_back(std::move(e));
    seq.children.push_back(std::move(body));
    return seq;
  }

  static void globalsIn(const ast::Expr& e, std::vector<const Symbol*>& out) {
    using ast::ExprKind;
    switch (e.kind) {
      case ExprKind::Name: {
        const Symbol* s = e.as<ast::NameExpr>().symbol;
        if (s && s->kind == SymbolKind::GlobalVar &&
            std::find(out.begin(), out.end(), s) == out.end()) {
          out.push_back(s);
        }
        return;
      }
      case ExprKind::Member:
        return globalsIn(*e.as<ast::MemberExpr>().base, out);
      case ExprKind::Index:
        globalsIn(*e.as<ast::IndexExpr>().base, out);
        return globalsIn(*e.as<ast::IndexExpr>().index, out);
      case ExprKind::Call:
        for (const ast::Arg& a : e.as<ast::CallExpr>().args) globalsIn(*a.value, out);
        return;
      case ExprKind::Unary:
        return globalsIn(*e.as<ast::UnaryExpr>().operand, out);
      case ExprKind::Binary:
        globalsIn(*e.as<ast::BinaryExpr>().lhs, out);
        return globalsIn(*e.as<ast::BinaryExpr>().rhs, out);
      case ExprKind::Array:
        for (const ast::ExprPtr& el : e.as<ast::ArrayLit>().elements) globalsIn(*el, out);
        return;
      default:
        return;
    }
  }

  /// The planner's globals the tree uses, initialised when it starts. The
  /// split IR lists no globals, so the ones the tree names are found here,
  /// in preorder.
  Element withGlobals(Element body, const Node& root, const Scope& scope) {
    std::vector<const Symbol*> globals;
    split::forEachNode(root, [&](const Node& n) {
      for (const PortBinding& a : n.args) {
        if (a.value) globalsIn(*a.value, globals);
      }
      if (n.expr) globalsIn(*n.expr, globals);
      if (n.assign_target) globalsIn(*n.assign_target, globals);
      if (n.channel >= 0) {
        const split::Channel& c = program_.channels.at(static_cast<std::size_t>(n.channel));
        for (const split::Field& f : c.command) {
          if (f.source) globalsIn(*f.source, globals);
        }
        for (const split::Field& f : c.state) {
          if (f.source) globalsIn(*f.source, globals);
        }
      }
    });
    Element seq{
        "Sequence", {{"_description", "canopy: initialises the planner's globals"}}, {}, {}};
    for (const Symbol* g : globals) {
      if (!g->var || !g->var->init) continue;
      ast::NameExpr target;
      target.name = g->name;
      target.symbol = g;
      seq.children.push_back(assignment(target, *g->var->init, Context{0, scope}));
    }
    if (seq.children.empty()) return body;
    seq.children.push_back(std::move(body));
    return seq;
  }

  Element emitSubtree(const Node& n, const Scope& scope) {
    const auto& decl = n.target->decl->as<ast::TreeDecl>();
    Scope inner{n.body_instance, scope.server, false};
    Element body =
        n.children.empty() ? Element{"AlwaysSuccess", {}, {}, {}} : emit(*n.children[0], inner);
    body = withLocals(std::move(body), n.body_instance, inner);
    std::string id = registerSubtree(decl.name.name, std::move(body));

    useModel(id, {"SubTree", oneLine(decl.doc), declaredPorts(decl.params, n.args)});
    Steps steps;
    Element e{"SubTree", {{"ID", id}}, {}, {}};
    for (const ast::Port& p : decl.params) {
      const PortBinding* bound = nullptr;
      for (const PortBinding& a : n.args) {
        if (a.port == p.name.name && a.value) bound = &a;
      }
      if (bound) {
        e.set(p.name.name, callPort(n, *bound, scope, steps));
      } else if (p.default_value) {
        if (std::optional<Value> v = fold(*p.default_value)) e.set(p.name.name, portLiteral(*v));
      }
    }
    return wrap(std::move(e), std::move(steps), "SubTree " + id, n);
  }

  /// Instances with the same XML share one BehaviorTree.
  std::string registerSubtree(const std::string& tree_name, Element body) {
    std::string text;
    print(text, body, 0);
    int uses = 0;
    for (const Subtree& s : subtrees_) {
      if (s.tree_name != tree_name) continue;
      if (s.text == text) return s.id;
      ++uses;
    }
    std::string id = uses == 0 ? tree_name : fmt::format("{}_{}", tree_name, uses + 1);
    subtrees_.push_back(
        Subtree{tree_name, id, text, Element{"BehaviorTree", {{"ID", id}}, {std::move(body)}, {}}});
    return id;
  }

  void topics(Element& e, const split::Channel& c) {
    e.set("channel", fmt::format("a{}", c.index));
    e.set("command_topic", c.command_topic);
    e.set("state_topic", c.state_topic);
    e.set("status_topic", c.status_topic);
  }

  static std::string fieldType(const split::Field& f) { return cppType(f.type); }

  std::vector<ModelPort> channelPorts(bool server) const {
    std::vector<ModelPort> ports = {
        {false, "channel", "std::string", {}, "the split point a_i"},
        {false,
         server ? "client" : "server",
         "std::string",
         {},
         server ? "the host that sends the command" : "the host that runs the cut-out subtree"},
        {false, "command_topic", "std::string", {}, "DDS topic of the command c_i"},
        {false, "state_topic", "std::string", {}, "DDS topic of the state x_i"},
        {false, "status_topic", "std::string", {}, "DDS topic of the status r_i"}};
    std::set<std::string> seen;
    for (const split::Channel& c : program_.channels) {
      if ((server ? c.server : c.client) != host_) continue;
      for (const split::Field& f : c.command) {
        if (seen.insert("c_" + f.name).second) {
          ports.push_back({server, "c_" + f.name, fieldType(f), {}, "command field " + f.name});
        }
      }
      for (const split::Field& f : c.state) {
        if (seen.insert("x_" + f.name).second) {
          ports.push_back({!server, "x_" + f.name, fieldType(f), {}, "state field " + f.name});
        }
      }
    }
    return ports;
  }

  Element emitClient(const Node& n, const Scope& scope) {
    const split::Channel& c = program_.channels.at(static_cast<std::size_t>(n.channel));
    Element e{"CanopyActionClient", {}, {}, {}};
    topics(e, c);
    e.set("server", program_.hosts.at(c.server).name);
    Steps steps;
    for (const split::Field& f : c.command) {
      if (!f.source) continue;
      e.set("c_" + f.name,
            input(*f.source, Context{f.instance, scope}, temporary(n, "c_" + f.name), steps));
    }
    for (const split::Field& f : c.state) {
      if (!f.source) continue;
      e.set("x_" + f.name,
            output(*f.source, Context{f.instance, scope}, temporary(n, "x_" + f.name), steps));
    }
    useModel("CanopyActionClient",
             {"Action",
              "canopy: sends the command to the server and reports its status (the paper's "
              "Algorithm 1)",
              channelPorts(false)});
    return wrap(std::move(e), std::move(steps), "CanopyActionClient", n);
  }

  Element emitServer(const Node& n, const Scope& scope) {
    const split::Channel& c = program_.channels.at(static_cast<std::size_t>(n.channel));
    Scope inner = scope;
    inner.server = n.channel;
    Element e{"CanopyActionServer", {}, {}, {}};
    topics(e, c);
    e.set("client", program_.hosts.at(c.client).name);
    // fmt::format rather than "{" + s + "}": GCC 12 at -O3 reports a false -Wrestrict on the
    // inlined string concatenation.
    for (const split::Field& f : c.command)
      e.set(fmt::format("c_{}", f.name), fmt::format("{{{}}}", channelEntry(inner, f.name)));
    for (const split::Field& f : c.state)
      e.set(fmt::format("x_{}", f.name), fmt::format("{{{}}}", channelEntry(inner, f.name)));
    useModel("CanopyActionServer",
             {"Decorator",
              "canopy: runs its child for each command received and publishes its status and "
              "state (the paper's Algorithm 2)",
              channelPorts(true)});
    return children(std::move(e), n, inner);
  }

  Element emitKind(const Node& n, const Scope& scope) {
    switch (n.kind) {
      case IrNodeKind::Composite:
        return emitComposite(n, scope);
      case IrNodeKind::Decorator:
        return emitDecorator(n, scope);
      case IrNodeKind::IfThenElse:
        return children(Element{"IfThenElse", {}, {}, {}}, n, scope);
      case IrNodeKind::WhileDoElse:
        return children(Element{"WhileDoElse", {}, {}, {}}, n, scope);
      case IrNodeKind::ForEach: {
        useModel(
            "CanopyForEach",
            {"Control",
             "canopy: runs one instance of its child per live robot of the type, as robots "
             "join and leave",
             {{false, "robot_type", "std::string", {}, "the robot type"},
              {true, "robot", "std::string", {}, "the loop variable: this instance's robot"}}});
        Element e{"CanopyForEach", {}, {}, {}};
        e.set("robot_type", program_.hosts.at(n.robot).robot_type);
        e.set("robot", "{" + n.name + "}");
        return children(std::move(e), n, scope);
      }
      case IrNodeKind::Subtree:
        return emitSubtree(n, scope);
      case IrNodeKind::Action:
      case IrNodeKind::Condition:
        return emitCall(n, scope);
      case IrNodeKind::Check:
        return condition(*n.expr, Context{n.instance, scope});
      case IrNodeKind::Assign:
        return assignment(*n.assign_target, *n.expr, Context{n.instance, scope});
      case IrNodeKind::ActionClient:
        return emitClient(n, scope);
      case IrNodeKind::ActionServer:
        return emitServer(n, scope);
      case IrNodeKind::ServerSet:
        useModel("CanopyServerSet",
                 {"Control", "canopy: runs a robot's action servers side by side", {}});
        return children(Element{"CanopyServerSet", {}, {}, {}}, n, scope);
    }
    return Element{"AlwaysFailure", {}, {}, {}};
  }

  const SplitProgram& program_;
  split::HostId host_;
  std::vector<std::string> notes_;
  std::vector<Subtree> subtrees_;
  std::map<std::string, ModelNode> model_;
};

}  // namespace

std::vector<HostDocument> exportBtcppXml(const SplitProgram& program) {
  std::vector<HostDocument> out;
  for (const split::HostTree& t : program.trees) {
    if (!t.root) continue;
    HostExporter exporter(program, t.host);
    out.push_back(HostDocument{program.hosts.at(t.host).name, exporter.run(*t.root)});
  }
  return out;
}

}  // namespace canopy::btcpp
