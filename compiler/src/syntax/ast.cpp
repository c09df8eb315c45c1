#include "canopy/compiler/syntax/ast.h"

namespace canopy::ast {

const char* spelling(UnaryOp op) {
  return op == UnaryOp::Neg ? "-" : "!";
}

const char* spelling(BinaryOp op) {
  switch (op) {
    case BinaryOp::Mul:
      return "*";
    case BinaryOp::Div:
      return "/";
    case BinaryOp::Mod:
      return "%";
    case BinaryOp::Add:
      return "+";
    case BinaryOp::Sub:
      return "-";
    case BinaryOp::Lt:
      return "<";
    case BinaryOp::Le:
      return "<=";
    case BinaryOp::Gt:
      return ">";
    case BinaryOp::Ge:
      return ">=";
    case BinaryOp::Eq:
      return "==";
    case BinaryOp::Ne:
      return "!=";
    case BinaryOp::And:
      return "&&";
    case BinaryOp::Or:
      return "||";
  }
  return "?";
}

int precedence(BinaryOp op) {
  switch (op) {
    case BinaryOp::Mul:
    case BinaryOp::Div:
    case BinaryOp::Mod:
      return 6;
    case BinaryOp::Add:
    case BinaryOp::Sub:
      return 5;
    case BinaryOp::Lt:
    case BinaryOp::Le:
    case BinaryOp::Gt:
    case BinaryOp::Ge:
      return 4;
    case BinaryOp::Eq:
    case BinaryOp::Ne:
      return 3;
    case BinaryOp::And:
      return 2;
    case BinaryOp::Or:
      return 1;
  }
  return 0;
}

const char* spelling(CompositeKind k) {
  switch (k) {
    case CompositeKind::Sequence:
      return "sequence";
    case CompositeKind::ReactiveSequence:
      return "reactive sequence";
    case CompositeKind::MemorySequence:
      return "memory sequence";
    case CompositeKind::Fallback:
      return "fallback";
    case CompositeKind::ReactiveFallback:
      return "reactive fallback";
    case CompositeKind::Parallel:
      return "parallel";
    case CompositeKind::ParallelAll:
      return "parallel all";
    case CompositeKind::Pipeline:
      return "pipeline";
    case CompositeKind::RoundRobin:
      return "round_robin";
    case CompositeKind::Recovery:
      return "recovery";
  }
  return "?";
}

const char* spelling(DecoratorKind k) {
  switch (k) {
    case DecoratorKind::Repeat:
      return "repeat";
    case DecoratorKind::Retry:
      return "retry";
    case DecoratorKind::Invert:
      return "invert";
    case DecoratorKind::ForceSuccess:
      return "force success";
    case DecoratorKind::ForceFailure:
      return "force failure";
    case DecoratorKind::Timeout:
      return "timeout";
    case DecoratorKind::Delay:
      return "delay";
    case DecoratorKind::Once:
      return "once";
    case DecoratorKind::Throttle:
      return "throttle";
    case DecoratorKind::KeepRunning:
      return "keep_running";
  }
  return "?";
}

}  // namespace canopy::ast
