#include "canopy/format/node_kind.h"

#include <algorithm>
#include <array>

namespace canopy::format {

namespace {

using P = KindParam;
using F = ParamField;
constexpr std::int64_t kMs = 1'000'000;

constexpr P kParallelParams[] = {
    {"success", F::Count, -1,
     "children that must succeed; negative: counted from the number "
     "of children (-1 = all)"},
    {"failure", F::Count2, 1, "children whose failure fails the node; negative as for success"}};
constexpr P kParallelAllParams[] = {{"max_failures", F::Count, 1,
                                     "failures (after all children finished) that make it fail; "
                                     "negative: counted from the number of children"}};
constexpr P kRecoveryParams[] = {
    {"retries", F::Count, 1, "times the recovery child may run before giving up"}};
constexpr P kRepeatParams[] = {{"cycles", F::Count, 1, "successful runs required; -1: forever"}};
constexpr P kRetryParams[] = {{"attempts", F::Count, 1, "runs before failing; -1: forever"}};
constexpr P kTimeoutParams[] = {
    {"timeout", F::Duration, 0, "halt the child and fail after this long; 0: never"}};
constexpr P kDelayParams[] = {{"delay", F::Duration, 0, "wait this long before the child starts"}};
constexpr P kRunOnceParams[] = {
    {"then_skip", F::Flag, 1, "after the first run return SKIPPED (1) or the first result (0)"}};
constexpr P kRateParams[] = {
    {"period", F::Duration, 100 * kMs, "minimum time between two starts of the child"}};
constexpr P kSleepParams[] = {{"duration", F::Duration, 0, "RUNNING for this long, then SUCCESS"}};

constexpr auto kControl = KindCategory::Control;
constexpr auto kDecorator = KindCategory::Decorator;
constexpr auto kLeaf = KindCategory::Leaf;

constexpr std::array<KindInfo, kNodeKindCount> kKinds = {{
    {NodeKind::Sequence,
     "Sequence",
     kControl,
     1,
     -1,
     false,
     false,
     {},
     "Ticks children in order; resumes at the running child; fails at the first failure."},
    {NodeKind::SequenceWithMemory,
     "SequenceWithMemory",
     kControl,
     1,
     -1,
     false,
     false,
     {},
     "A Sequence that, after a failure, resumes at the failed child."},
    {NodeKind::ReactiveSequence,
     "ReactiveSequence",
     kControl,
     1,
     -1,
     false,
     false,
     {},
     "Re-ticks every child from the first each tick; halts the running one when an earlier "
     "child fails."},
    {NodeKind::Fallback,
     "Fallback",
     kControl,
     1,
     -1,
     false,
     false,
     {},
     "Ticks children in order until one does not fail."},
    {NodeKind::ReactiveFallback,
     "ReactiveFallback",
     kControl,
     1,
     -1,
     false,
     false,
     {},
     "Re-ticks every child from the first each tick; halts the running one when an earlier "
     "child succeeds."},
    {NodeKind::Parallel, "Parallel", kControl, 1, -1, false, false, kParallelParams,
     "Ticks all children each tick; succeeds or fails on thresholds and halts the rest."},
    {NodeKind::ParallelAll, "ParallelAll", kControl, 1, -1, false, false, kParallelAllParams,
     "Ticks all children until every one has finished."},
    {NodeKind::IfThenElse,
     "IfThenElse",
     kControl,
     2,
     3,
     false,
     false,
     {},
     "Condition child, then-child, optional else-child; the condition is not re-checked while a "
     "branch runs."},
    {NodeKind::WhileDoElse,
     "WhileDoElse",
     kControl,
     2,
     3,
     false,
     false,
     {},
     "Like IfThenElse but re-checks the condition every tick, halting the other branch."},
    {NodeKind::Recovery, "RecoveryNode", kControl, 2, 2, false, false, kRecoveryParams,
     "Nav2: runs the second child when the first fails, then retries the first."},
    {NodeKind::PipelineSequence,
     "PipelineSequence",
     kControl,
     1,
     -1,
     false,
     false,
     {},
     "Nav2: re-ticks earlier children while a later one runs."},
    {NodeKind::RoundRobin,
     "RoundRobin",
     kControl,
     1,
     -1,
     false,
     false,
     {},
     "Nav2: ticks children in turn; the next tick starts at the child after the last success."},
    {NodeKind::Inverter,
     "Inverter",
     kDecorator,
     1,
     1,
     false,
     false,
     {},
     "Swaps SUCCESS and FAILURE."},
    {NodeKind::ForceSuccess,
     "ForceSuccess",
     kDecorator,
     1,
     1,
     false,
     false,
     {},
     "A finished child is SUCCESS."},
    {NodeKind::ForceFailure,
     "ForceFailure",
     kDecorator,
     1,
     1,
     false,
     false,
     {},
     "A finished child is FAILURE."},
    {NodeKind::Repeat, "Repeat", kDecorator, 1, 1, false, false, kRepeatParams,
     "Runs the child until it succeeded `cycles` times; fails when it fails."},
    {NodeKind::RetryUntilSuccessful, "RetryUntilSuccessful", kDecorator, 1, 1, false, false,
     kRetryParams, "Runs the child until it succeeds, at most `attempts` times."},
    {NodeKind::KeepRunningUntilFailure,
     "KeepRunningUntilFailure",
     kDecorator,
     1,
     1,
     false,
     false,
     {},
     "RUNNING while the child succeeds; FAILURE when it fails."},
    {NodeKind::Timeout, "Timeout", kDecorator, 1, 1, false, false, kTimeoutParams,
     "Halts the child and fails when it runs longer than `timeout`."},
    {NodeKind::Delay, "Delay", kDecorator, 1, 1, false, false, kDelayParams,
     "RUNNING for `delay`, then runs the child."},
    {NodeKind::RunOnce, "RunOnce", kDecorator, 1, 1, false, false, kRunOnceParams,
     "Runs the child to completion once, never again."},
    {NodeKind::RateController, "RateController", kDecorator, 1, 1, false, false, kRateParams,
     "Nav2: starts the child at most once per `period`."},
    {NodeKind::AlwaysSuccess, "AlwaysSuccess", kLeaf, 0, 0, false, false, {}, "SUCCESS."},
    {NodeKind::AlwaysFailure, "AlwaysFailure", kLeaf, 0, 0, false, false, {}, "FAILURE."},
    {NodeKind::Script,
     "Script",
     kLeaf,
     0,
     0,
     true,
     false,
     {},
     "Evaluates an assignment expression (SetBlackboard); SUCCESS unless it fails at run time."},
    {NodeKind::Condition,
     "Condition",
     kLeaf,
     0,
     0,
     true,
     false,
     {},
     "Evaluates a boolean expression: SUCCESS when true, FAILURE when false."},
    {NodeKind::Sleep, "Sleep", kLeaf, 0, 0, false, false, kSleepParams,
     "RUNNING for `duration`, then SUCCESS."},
    {NodeKind::UserNode,
     "UserNode",
     kLeaf,
     0,
     0,
     false,
     false,
     {},
     "A registered C++ action or condition."},
    {NodeKind::ActionClient,
     "ActionClient",
     kLeaf,
     0,
     0,
     false,
     true,
     {},
     "Sends a goal through a channel and mirrors the remote server's result."},
    {NodeKind::ServerRoot,
     "ServerRoot",
     kDecorator,
     1,
     1,
     false,
     true,
     {},
     "Runs its child for each goal arriving on a channel and replies with the result."},
    {NodeKind::ForEach,
     "ForEach",
     kControl,
     1,
     1,
     false,
     false,
     {},
     "Runs one instance of its child per live robot of `type`, like ParallelAll over them; "
     "RUNNING while there are none."},
}};

}  // namespace

const KindInfo& kindInfo(NodeKind kind) {
  return kKinds[static_cast<int>(kind)];
}

std::span<const KindInfo> allKinds() {
  return kKinds;
}

std::optional<NodeKind> kindFromName(std::string_view name) {
  // Called once per node when a tree file is read: bucket the kinds by name length and first
  // letter instead of hashing the name (usually one comparison).
  struct Table {
    std::array<std::array<std::int8_t, 4>, 64 * 4> buckets{};  // (length, letter class) -> kinds
    Table() {
      for (auto& b : buckets) b.fill(-1);
      for (const KindInfo& info : kKinds) {
        auto& b = buckets[slot(info.name)];
        for (auto& entry : b) {
          if (entry < 0) {
            entry = static_cast<std::int8_t>(info.kind);
            break;
          }
        }
      }
    }
    static std::size_t slot(std::string_view n) {
      return (std::min<std::size_t>(n.size(), 63) << 2) | (static_cast<unsigned char>(n[0]) & 3u);
    }
  };
  static const Table kTable;
  if (name.empty()) return std::nullopt;
  for (const std::int8_t k : kTable.buckets[Table::slot(name)]) {
    if (k < 0) break;
    if (kKinds[static_cast<std::size_t>(k)].name == name) return static_cast<NodeKind>(k);
  }
  return std::nullopt;
}

}  // namespace canopy::format
