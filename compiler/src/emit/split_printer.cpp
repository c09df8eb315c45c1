#include "canopy/compiler/emit/split_printer.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cctype>
#include <optional>
#include <ostream>

#include "canopy/compiler/sema/constant_folding.h"

namespace canopy::split {

std::string tickText(std::int64_t ns) {
  if (ns == 0) return "default";
  if (ns % 1000000000 == 0) return fmt::format("{}s", ns / 1000000000);
  if (ns % 1000000 == 0) return fmt::format("{}ms", ns / 1000000);
  if (ns % 1000 == 0) return fmt::format("{}us", ns / 1000);
  return fmt::format("{}ns", ns);
}

namespace {

/// The expression as written and, when it is a constant written otherwise, what it folds to:
/// `same (= false)`, as the bundle and the BT.CPP export compute it.
std::string valueText(const ast::Expr& e) {
  std::string text = exprText(e);
  const bool literal = e.kind == ast::ExprKind::Int || e.kind == ast::ExprKind::Float ||
                       e.kind == ast::ExprKind::Duration || e.kind == ast::ExprKind::String ||
                       e.kind == ast::ExprKind::Bool;
  if (std::optional<Constant> v = literal ? std::nullopt : foldConstant(e)) {
    if (std::string folded = constantText(*v); folded != text) text += " (= " + folded + ")";
  }
  return text;
}

std::string argsText(const std::vector<PortBinding>& args) {
  std::string out;
  for (const PortBinding& a : args) {
    if (!out.empty()) out += ", ";
    if (!a.port.empty()) out += a.port + (a.output ? " -> " : " = ");
    out += a.value ? valueText(*a.value) : "?";
  }
  return out;
}

std::string withArgs(const std::string& name, const std::vector<PortBinding>& args) {
  return args.empty() ? name : name + "(" + argsText(args) + ")";
}

std::string localsText(const Instance& inst) {
  std::string out;
  for (const ast::LocalVarStmt* l : inst.locals) {
    out += out.empty() ? " {" : "; ";
    out += "var " + l->var.name.name + ": " + l->symbol->type.str();
    if (l->var.init) out += " = " + valueText(*l->var.init);
  }
  return out.empty() ? out : out + "}";
}

std::string hostKindText(const Host& h) {
  switch (h.kind) {
    case HostKind::Planner:
      return "planner";
    case HostKind::Robot:
      return "robot " + h.robot_type;
    case HostKind::EachRobot:
      return "every " + h.robot_type + " robot";
  }
  return {};
}

/// A server's call reads its inputs from the command c_i and writes its
/// outputs to the state x_i.
std::string channelArgsText(const Node& n) {
  std::string out;
  for (const PortBinding& a : n.args) {
    if (a.type.kind == TypeKind::Robot) continue;
    if (!out.empty()) out += ", ";
    int i = n.ports_from_channel + 1;
    out += a.output ? fmt::format("{} -> x{}.{}", a.port, i, a.port)
                    : fmt::format("{} = c{}.{}", a.port, i, a.port);
  }
  return out;
}

std::string callArgsText(const Node& n) {
  return n.ports_from_channel >= 0 ? channelArgsText(n) : argsText(n.args);
}

}  // namespace

std::string nodeLabel(const Node& n, const SplitProgram& program) {
  switch (n.kind) {
    case IrNodeKind::Composite:
      if (n.composite == ast::CompositeKind::ParallelAll && n.args.empty()) {
        return "Parallel(success = all)";
      }
      return withArgs(paperName(n.composite), n.args);
    case IrNodeKind::Decorator:
      return withArgs(paperName(n.decorator), n.args);
    case IrNodeKind::IfThenElse:
      return "IfThenElse";
    case IrNodeKind::WhileDoElse:
      return "WhileDoElse";
    case IrNodeKind::ForEach: {
      const Host& h = program.hosts.at(n.robot);
      return fmt::format("ForEach({}: {})", n.name, h.robot_type);
    }
    case IrNodeKind::Subtree:
      return fmt::format("Subtree {}({}){}", n.name, callArgsText(n),
                         localsText(program.instances.at(n.body_instance)));
    case IrNodeKind::Action:
      return fmt::format("Action {}({})", n.name, callArgsText(n));
    case IrNodeKind::Condition:
      return fmt::format("Condition {}({})", n.name, callArgsText(n));
    case IrNodeKind::Check:
      return fmt::format("Check({})", valueText(*n.expr));
    case IrNodeKind::Assign:
      return fmt::format("SetBlackboard({} = {})", exprText(*n.assign_target), valueText(*n.expr));
    case IrNodeKind::ActionClient: {
      const Channel& c = program.channels.at(static_cast<std::size_t>(n.channel));
      return fmt::format("ActionClient a{} -> {}", c.index, c.channel_name);
    }
    case IrNodeKind::ActionServer: {
      const Channel& c = program.channels.at(static_cast<std::size_t>(n.channel));
      return fmt::format("ActionServer a{}^d <- {}", c.index, c.channel_name);
    }
    case IrNodeKind::ServerSet:
      return "ServerSet";
  }
  return "?";
}

namespace {

void printNode(std::ostream& out, const Node& n, const SplitProgram& program, int depth) {
  out << std::string(static_cast<std::size_t>(depth) * 2, ' ') << nodeLabel(n, program) << '\n';
  for (const NodePtr& c : n.children) printNode(out, *c, program, depth + 1);
}

std::string location(const SourceRange& r, const SourceManager& sources) {
  if (!r.valid()) return "?";
  return fmt::format("{}:{}:{}", sources.file(r.file).path(), r.begin.line, r.begin.column);
}

void printFields(std::ostream& out, const char* what, const std::string& topic,
                 const std::vector<Field>& fields) {
  out << fmt::format("  {:<8}{}", what, topic);
  if (fields.empty()) {
    out << " {}\n";
    return;
  }
  out << " {";
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const Field& f = fields[i];
    out << (i ? ", " : " ") << f.name << ": " << f.type.str();
    if (f.source) out << (std::string(what) == "command" ? " = " : " -> ") << valueText(*f.source);
  }
  out << " }\n";
}

}  // namespace

void printSplit(std::ostream& out, const SplitProgram& program, const SourceManager& sources) {
  std::string roots;
  for (const HostTree& t : program.trees) {
    if (!t.root) continue;
    roots += (roots.empty() ? "" : ", ") + std::string("T_") + program.hosts.at(t.host).name;
  }
  out << "AsyncParallel(" << roots << ")\n";
  for (const HostTree& t : program.trees) {
    const Host& h = program.hosts.at(t.host);
    out << fmt::format("\nT_{} = host {} ({}, tick {})", h.name, h.name, hostKindText(h),
                       tickText(h.tick_nanoseconds));
    if (!t.root) {
      out << ": serves no channel\n";
      continue;
    }
    out << '\n';
    printNode(out, *t.root, program, 1);
  }
  for (const Channel& c : program.channels) {
    out << fmt::format("\nchannel a{} = {{c{}, x{}, r{}}}: {} -> {}, {} at {}\n", c.index, c.index,
                       c.index, c.index, program.hosts.at(c.client).name,
                       program.hosts.at(c.server).name, c.label, location(c.range, sources));
    printFields(out, "command", c.command_topic, c.command);
    printFields(out, "state", c.state_topic, c.state);
    out << fmt::format("  {:<8}{} {{ Running | Success | Failure }}\n", "status", c.status_topic);
  }
}

// ------------------------------------------------------------------ Graphviz

namespace {

std::string dotEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out;
}

std::string clusterId(const Host& h) {
  std::string id;
  for (char c : h.name) id += (c == ' ') ? '_' : c;
  return id;
}

/// The usual BT pictures: symbols for control nodes, boxes for actions,
/// ellipses for conditions.
std::string dotAttributes(const Node& n, const SplitProgram& program) {
  auto control = [](const std::string& symbol, const std::string& tooltip) {
    return fmt::format("shape=square, label=\"{}\", tooltip=\"{}\"", symbol, dotEscape(tooltip));
  };
  std::string label = nodeLabel(n, program);
  switch (n.kind) {
    case IrNodeKind::Composite:
      switch (n.composite) {
        case ast::CompositeKind::Sequence:
        case ast::CompositeKind::MemorySequence:
          return control("→", label);
        case ast::CompositeKind::ReactiveSequence:
          return control("→ᴿ", label);
        case ast::CompositeKind::Fallback:
          return control("?", label);
        case ast::CompositeKind::ReactiveFallback:
          return control("?ᴿ", label);
        case ast::CompositeKind::Parallel:
        case ast::CompositeKind::ParallelAll:
          return control("⇉", label);
        default:
          return control(paperName(n.composite), label);
      }
    case IrNodeKind::Decorator:
      return fmt::format("shape=diamond, label=\"◇ {}\"", dotEscape(label));
    case IrNodeKind::IfThenElse:
      return control("if", label);
    case IrNodeKind::WhileDoElse:
      return control("while", label);
    case IrNodeKind::ServerSet:
      return control("⇉ servers", label);
    case IrNodeKind::ForEach:
      return fmt::format("shape=diamond, label=\"{}\"", dotEscape(label));
    case IrNodeKind::Subtree:
      return fmt::format("shape=box, style=dashed, label=\"{}\"", dotEscape(n.name));
    case IrNodeKind::Condition:
    case IrNodeKind::Check:
      return fmt::format("shape=ellipse, label=\"{}\"", dotEscape(label));
    case IrNodeKind::ActionClient:
    case IrNodeKind::ActionServer:
      return fmt::format("shape=box, style=\"rounded,bold\", label=\"{}\"", dotEscape(label));
    case IrNodeKind::Action:
    case IrNodeKind::Assign:
      return fmt::format("shape=box, label=\"{}\"", dotEscape(label));
  }
  return {};
}

/// A node's picture with its host's channels made anonymous (`c1.goal` -> `c.goal`, the server
/// of `/r1/navigate` -> of `~/navigate`): the same for every robot of a type running one tree.
std::string anonymousAttributes(const Node& n, const SplitProgram& program) {
  if (n.kind == IrNodeKind::ActionServer) {
    return "server " + program.channels.at(static_cast<std::size_t>(n.channel)).name;
  }
  std::string text = dotAttributes(n, program);
  for (const Channel& c : program.channels) {
    const std::string field = fmt::format("c{}.", c.index);
    for (std::size_t at = text.find(field); at != std::string::npos; at = text.find(field, at)) {
      const bool starts = at == 0 || !std::isalnum(static_cast<unsigned char>(text[at - 1]));
      if (starts) text.replace(at, field.size(), "c.");
      at += starts ? 2 : field.size();
    }
  }
  return text;
}

void collectSignature(const Node& n, const SplitProgram& program, std::string& out) {
  out += anonymousAttributes(n, program);
  out += '(';
  for (const NodePtr& c : n.children) collectSignature(*c, program, out);
  out += ')';
}

struct DotWriter {
  std::ostream& out;
  const SplitProgram& program;
  std::vector<std::string> client_ids, server_ids;
  int next = 0;
  /// Drawing a group of robots: their names, for the servers' labels.
  const std::vector<std::string>* group = nullptr;
  bool short_labels = false;

  std::string emit(const Node& n, const std::string& prefix) {
    std::string id = fmt::format("{}_n{}", prefix, next++);
    std::string attributes = dotAttributes(n, program);
    if (short_labels) {
      // The shape says what the node is: a box is an action, an ellipse a condition.
      for (const char* kind : {"label=\"Action ", "label=\"Condition ", "label=\"SetBlackboard"}) {
        const std::size_t at = attributes.find(kind);
        if (at == std::string::npos) continue;
        const std::size_t skip =
            std::string_view(kind).size() - std::string_view("label=\"").size();
        attributes.erase(at + std::string_view("label=\"").size(),
                         std::string_view(kind) == "label=\"SetBlackboard" ? 0 : skip);
      }
    }
    if (group != nullptr && n.kind == IrNodeKind::ActionServer) {
      const Channel& c = program.channels.at(static_cast<std::size_t>(n.channel));
      attributes = fmt::format("shape=box, style=\"rounded,bold\", label=\"ActionServer <- ~/{}\"",
                               dotEscape(c.name));
    }
    out << fmt::format("    {} [{}];\n", id, attributes);
    if (n.kind == IrNodeKind::ActionClient) client_ids.at(static_cast<std::size_t>(n.channel)) = id;
    if (n.kind == IrNodeKind::ActionServer) server_ids.at(static_cast<std::size_t>(n.channel)) = id;
    for (const NodePtr& c : n.children) {
      std::string child = emit(*c, prefix);
      out << fmt::format("    {} -> {};\n", id, child);
    }
    return id;
  }
};

}  // namespace

void printDot(std::ostream& out, const SplitProgram& program, DotLayout layout) {
  out << "digraph canopy {\n"
         "  compound=true;\n"
         "  node [fontname=\"Helvetica\"];\n"
         "  edge [arrowhead=none];\n";
  // By type, trees grow left to right: a behavior tree is much wider than deep, so the picture
  // is then narrow enough to read at a page's width.
  if (layout == DotLayout::ByType) out << "  rankdir=LR;\n  ranksep=0.25;\n";
  DotWriter w{out, program, std::vector<std::string>(program.channels.size()),
              std::vector<std::string>(program.channels.size())};
  w.short_labels = layout == DotLayout::ByType;
  // The hosts to draw, each with the robots it stands for (ByType: the first robot of each set
  // of robots of one type with the same tree).
  struct Drawn {
    const HostTree* tree;
    std::vector<std::string> names;
    std::string signature;
  };
  std::vector<Drawn> drawn;
  std::vector<std::size_t> drawn_as(program.trees.size(), 0);  // tree -> index into drawn
  for (std::size_t i = 0; i < program.trees.size(); ++i) {
    const HostTree& t = program.trees[i];
    if (!t.root) continue;
    const Host& h = program.hosts.at(t.host);
    std::string signature;
    if (layout == DotLayout::ByType && h.kind == HostKind::Robot) {
      signature = h.robot_type + ":";
      collectSignature(*t.root, program, signature);
      const auto same = std::find_if(drawn.begin(), drawn.end(),
                                     [&](const Drawn& d) { return d.signature == signature; });
      if (same != drawn.end()) {
        same->names.push_back(h.name);
        drawn_as[i] = static_cast<std::size_t>(same - drawn.begin());
        continue;
      }
    }
    drawn_as[i] = drawn.size();
    drawn.push_back({&t, {h.name}, signature});
  }
  for (const Drawn& d : drawn) {
    const Host& h = program.hosts.at(d.tree->host);
    const std::string id = clusterId(h);
    const bool group = d.names.size() > 1;
    const std::string title =
        group ? fmt::format("{} — {}", fmt::join(d.names, ", "), h.robot_type) : h.name;
    out << fmt::format("  subgraph cluster_{} {{\n    label=\"{} ({}, tick {})\";\n", id,
                       dotEscape(title), hostKindText(h), tickText(h.tick_nanoseconds));
    w.next = 0;
    w.group = group ? &d.names : nullptr;
    w.emit(*d.tree->root, id);
    out << "  }\n";
  }
  // A robot drawn as part of a group has no nodes of its own: its channels end at the group's
  // server of the same channel name, and only the first such edge is labelled, with them all.
  std::vector<std::string> labelled;
  for (const Channel& c : program.channels) {
    std::string server = w.server_ids.at(c.index - 1);
    std::string label = c.channel_name;
    for (std::size_t i = 0; i < program.trees.size() && server.empty(); ++i) {
      if (program.trees[i].host != c.server) continue;
      const Drawn& d = drawn.at(drawn_as[i]);
      for (const Channel& other : program.channels) {
        if (other.name == c.name && other.server == d.tree->host) {
          server = w.server_ids.at(other.index - 1);
        }
      }
    }
    for (const Drawn& d : drawn) {
      if (d.names.size() < 2 || std::find(d.names.begin(), d.names.end(),
                                          program.hosts.at(c.server).name) == d.names.end()) {
        continue;
      }
      const std::string key = d.signature + "/" + c.name;
      const bool first = std::find(labelled.begin(), labelled.end(), key) == labelled.end();
      if (first) labelled.push_back(key);
      label = first ? fmt::format("/{{{}}}/{}", fmt::join(d.names, ","), c.name) : "";
    }
    out << fmt::format(
        "  {} -> {} [style=dashed, arrowhead=normal, constraint=false, label=\"{}\"];\n",
        w.client_ids.at(c.index - 1), server, dotEscape(label));
  }
  out << "}\n";
}

}  // namespace canopy::split
