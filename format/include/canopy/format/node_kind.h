#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

namespace canopy::format {

/// Every built-in node kind. The numeric values are part of the TreeSpec format (version 1):
/// append new kinds at the end, never renumber.
enum class NodeKind : std::uint8_t {
  // Control nodes.
  Sequence = 0,
  SequenceWithMemory = 1,
  ReactiveSequence = 2,
  Fallback = 3,
  ReactiveFallback = 4,
  Parallel = 5,
  ParallelAll = 6,
  IfThenElse = 7,
  WhileDoElse = 8,
  Recovery = 9,
  PipelineSequence = 10,
  RoundRobin = 11,
  // Decorators.
  Inverter = 12,
  ForceSuccess = 13,
  ForceFailure = 14,
  Repeat = 15,
  RetryUntilSuccessful = 16,
  KeepRunningUntilFailure = 17,
  Timeout = 18,
  Delay = 19,
  RunOnce = 20,
  RateController = 21,
  // Leaves.
  AlwaysSuccess = 22,
  AlwaysFailure = 23,
  Script = 24,
  Condition = 25,
  Sleep = 26,
  UserNode = 27,
  ActionClient = 28,
  // The root of the subtree that serves a remote ActionClient: one child.
  ServerRoot = 29,
  // `for each r: Type { body }`: one instance of its one child per live robot of the type named
  // by NodeSpec::user_type (robot_directory.h; status rule in docs/language.md).
  ForEach = 30,
};

inline constexpr int kNodeKindCount = 31;

enum class KindCategory : std::uint8_t { Control, Decorator, Leaf };

/// Which NodeSpec field a kind's parameter lives in.
enum class ParamField : std::uint8_t { Count, Count2, Flag, Duration };

/// One numeric parameter of a built-in kind, as the tree format and the manifest spell it.
struct KindParam {
  std::string_view key;  ///< e.g. "success" for Parallel's success threshold.
  ParamField field;
  std::int64_t default_value;  ///< Durations in nanoseconds; flags 0/1.
  std::string_view description;
};

/// The static description of a built-in kind: the one place built-ins are declared.
struct KindInfo {
  NodeKind kind;
  std::string_view name;  ///< BehaviorTree.CPP / Nav2 registration name.
  KindCategory category;
  int min_children;
  int max_children;  ///< -1: unbounded.
  bool uses_expression;
  bool uses_channel;
  std::span<const KindParam> params;
  std::string_view description;
};

const KindInfo& kindInfo(NodeKind kind);
std::span<const KindInfo> allKinds();
std::optional<NodeKind> kindFromName(std::string_view name);

}  // namespace canopy::format
