#include "canopy/compiler/split/split_ir.h"

#include <fmt/format.h>

#include <cctype>

#include "canopy/format/channel_names.h"

namespace canopy::split {

std::string topicToken(const std::string& name) {
  std::string out;
  for (std::size_t i = 0; i < name.size(); ++i) {
    unsigned char c = static_cast<unsigned char>(name[i]);
    bool upper = std::isupper(c) != 0;
    // A capital starts a word unless it continues an acronym (`IMU` in `ReadIMUData`).
    if (upper && i > 0 && !out.empty() && out.back() != '_') {
      unsigned char prev = static_cast<unsigned char>(name[i - 1]);
      bool next_lower =
          i + 1 < name.size() && std::islower(static_cast<unsigned char>(name[i + 1]));
      if (!std::isupper(prev) || next_lower) out += '_';
    }
    out += static_cast<char>(std::tolower(c));
  }
  return out;
}

std::string topicPrefix(const Host& host, const std::string& token) {
  if (host.kind == HostKind::EachRobot) return format::eachRobotChannelName(token);
  return format::channelName(host.name, token);
}

namespace {

void appendExpr(std::string& out, const ast::Expr& e, int parent_precedence);

void appendArgs(std::string& out, const std::vector<ast::Arg>& args) {
  out += '(';
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (i) out += ", ";
    if (args[i].name) out += args[i].name->name + (args[i].output ? " -> " : " = ");
    appendExpr(out, *args[i].value, 0);
  }
  out += ')';
}

void appendExpr(std::string& out, const ast::Expr& e, int parent_precedence) {
  using ast::ExprKind;
  switch (e.kind) {
    case ExprKind::Int:
      out += std::to_string(e.as<ast::IntLit>().value);
      break;
    case ExprKind::Float:
      out += e.as<ast::FloatLit>().spelling;
      break;
    case ExprKind::Duration:
      out += e.as<ast::DurationLit>().spelling;
      break;
    case ExprKind::String: {
      out += '"';
      for (char c : e.as<ast::StringLit>().value) {
        if (c == '"' || c == '\\') out += '\\';
        out += c;
      }
      out += '"';
      break;
    }
    case ExprKind::Bool:
      out += e.as<ast::BoolLit>().value ? "true" : "false";
      break;
    case ExprKind::Name:
      out += e.as<ast::NameExpr>().name;
      break;
    case ExprKind::Member: {
      auto& m = e.as<ast::MemberExpr>();
      appendExpr(out, *m.base, 100);
      out += "." + m.member.name;
      break;
    }
    case ExprKind::Index: {
      auto& i = e.as<ast::IndexExpr>();
      appendExpr(out, *i.base, 100);
      out += '[';
      appendExpr(out, *i.index, 0);
      out += ']';
      break;
    }
    case ExprKind::Call: {
      auto& c = e.as<ast::CallExpr>();
      appendExpr(out, *c.callee, 100);
      appendArgs(out, c.args);
      break;
    }
    case ExprKind::Unary: {
      auto& u = e.as<ast::UnaryExpr>();
      out += ast::spelling(u.op);
      appendExpr(out, *u.operand, 99);
      break;
    }
    case ExprKind::Binary: {
      auto& b = e.as<ast::BinaryExpr>();
      int p = ast::precedence(b.op);
      if (p < parent_precedence) out += '(';
      appendExpr(out, *b.lhs, p);
      out += fmt::format(" {} ", ast::spelling(b.op));
      appendExpr(out, *b.rhs, p + 1);
      if (p < parent_precedence) out += ')';
      break;
    }
    case ExprKind::Array: {
      auto& a = e.as<ast::ArrayLit>();
      out += '[';
      for (std::size_t i = 0; i < a.elements.size(); ++i) {
        if (i) out += ", ";
        appendExpr(out, *a.elements[i], 0);
      }
      out += ']';
      break;
    }
    case ExprKind::Error:
      out += "<error>";
      break;
  }
}

}  // namespace

std::string exprText(const ast::Expr& e) {
  std::string out;
  appendExpr(out, e, 0);
  return out;
}

const char* irNodeKindName(IrNodeKind k) {
  switch (k) {
    case IrNodeKind::Composite:
      return "Composite";
    case IrNodeKind::Decorator:
      return "Decorator";
    case IrNodeKind::IfThenElse:
      return "IfThenElse";
    case IrNodeKind::WhileDoElse:
      return "WhileDoElse";
    case IrNodeKind::ForEach:
      return "ForEach";
    case IrNodeKind::Subtree:
      return "Subtree";
    case IrNodeKind::Action:
      return "Action";
    case IrNodeKind::Condition:
      return "Condition";
    case IrNodeKind::Check:
      return "Check";
    case IrNodeKind::Assign:
      return "SetBlackboard";
    case IrNodeKind::ActionClient:
      return "ActionClient";
    case IrNodeKind::ActionServer:
      return "ActionServer";
    case IrNodeKind::ServerSet:
      return "ServerSet";
  }
  return "?";
}

std::string paperName(ast::CompositeKind k) {
  using ast::CompositeKind;
  switch (k) {
    case CompositeKind::Sequence:
      return "Sequence";
    case CompositeKind::ReactiveSequence:
      return "ReactiveSequence";
    case CompositeKind::MemorySequence:
      return "MemorySequence";
    case CompositeKind::Fallback:
      return "Fallback";
    case CompositeKind::ReactiveFallback:
      return "ReactiveFallback";
    case CompositeKind::Parallel:
      return "Parallel";
    case CompositeKind::ParallelAll:
      return "Parallel";
    case CompositeKind::Pipeline:
      return "Pipeline";
    case CompositeKind::RoundRobin:
      return "RoundRobin";
    case CompositeKind::Recovery:
      return "Recovery";
  }
  return "?";
}

std::string paperName(ast::DecoratorKind k) {
  using ast::DecoratorKind;
  switch (k) {
    case DecoratorKind::Repeat:
      return "Repeat";
    case DecoratorKind::Retry:
      return "Retry";
    case DecoratorKind::Invert:
      return "Invert";
    case DecoratorKind::ForceSuccess:
      return "ForceSuccess";
    case DecoratorKind::ForceFailure:
      return "ForceFailure";
    case DecoratorKind::Timeout:
      return "Timeout";
    case DecoratorKind::Delay:
      return "Delay";
    case DecoratorKind::Once:
      return "Once";
    case DecoratorKind::Throttle:
      return "Throttle";
    case DecoratorKind::KeepRunning:
      return "KeepRunning";
  }
  return "?";
}

}  // namespace canopy::split
