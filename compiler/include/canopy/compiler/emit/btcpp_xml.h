#pragma once
/// `--emit=btcpp-xml`: the split program as BehaviorTree.CPP v4 XML, one
/// document per host, for Groot2 and for BT.CPP once the node types are
/// registered. Reads only the split IR (split_ir.h); deterministic.
///
/// Document: `<root BTCPP_format="4" main_tree_to_execute="T_<host>">`, the
/// host's tree as `<BehaviorTree ID="T_<host>">`, every tree instance as its
/// own `<BehaviorTree>` referenced by `<SubTree ID=... port="...">` with every
/// parameter remapped explicitly (never `_autoremap`), then a
/// `<TreeNodesModel>` declaring every node that is not a BT.CPP built-in.
/// Instances whose XML is identical share one `<BehaviorTree>`; differing
/// instances of one tree (their splits differ) are `Name`, `Name_2`, ...
///
/// Blackboards: BT.CPP gives each SubTree its own blackboard, so a tree's
/// parameters and locals keep their names (`{goal}`); planner globals are
/// read through the root blackboard (`{@name}`). A robot's servers write the
/// command field F of channel a<K> to `{aK_F}` in the robot's root
/// blackboard and publish the state fields from there, so two servers on
/// one robot never share an entry; nodes cut out with the server read those
/// entries. Temporaries for arguments BT.CPP cannot evaluate in a port are
/// `{canopy_<node id>_<port>}`, unique per program.
///
/// Mapping (canopy → XML):
///   sequence / memory sequence / reactive sequence → Sequence /
///     SequenceWithMemory / ReactiveSequence; fallback, reactive fallback →
///     Fallback, ReactiveFallback; parallel(success, failure) → Parallel
///     success_count (default -1 = all) failure_count (default 1);
///     parallel all(max_failures) → ParallelAll max_failures (default 1);
///     pipeline, round_robin, recovery(retries) → Nav2 PipelineSequence,
///     RoundRobin wrap_around="true" (Nav2's default, false, fails after the
///     last child), RecoveryNode number_of_retries (default 1)
///   repeat(n) → Repeat num_cycles (-1 forever); retry(n) →
///     RetryUntilSuccessful num_attempts; invert → Inverter; force success /
///     failure → ForceSuccess / ForceFailure; timeout(d) → Timeout msec;
///     delay(d) → Delay delay_msec; once → RunOnce then_skip="true";
///     throttle(d) → Nav2 RateController hz = 1 s / d; keep_running →
///     KeepRunningUntilFailure
///   if / while → IfThenElse / WhileDoElse
///   action and condition calls → `<Name port="...">`: constants folded to
///     BT.CPP's string forms (durations in ms, Pose2D `x;y;yaw`, bools
///     `true`/`false`, scalar arrays `a;b;c`, other arrays `json:`),
///     variables `{name}`; declared in the model with their `///` docs
///   check e → ScriptCondition; x = e → Script `x := e`
///   expressions BT.CPP's script cannot evaluate (`%`, integer `/`, `len`,
///     `abs`, `min`, `max`, indexing, `p.x`, `Pose2D(...)` of variables,
///     arrays, quotes in strings) → CanopyScript / CanopyCondition with the
///     expression in canopy syntax over blackboard names; an argument port
///     bound to one is computed into a temporary by a Script or
///     CanopyScript in front of the call, both under a Sequence
///   for each → CanopyForEach; action client / server → CanopyActionClient /
///     CanopyActionServer with the channel's topics, command fields as ports
///     `c_F`, state fields as `x_F`; several servers → CanopyServerSet
///   `///` comments on tree nodes → `_description`

#include <string>
#include <vector>

#include "canopy/compiler/split/split_ir.h"

namespace canopy::btcpp {

/// One host's XML document.
struct HostDocument {
  std::string host;  ///< the host's name: `tpu`, `r1`, `each_Turtle`
  std::string xml;   ///< a complete document ending in a newline
};

/// One document per host that runs a tree, in `program.hosts` order; a
/// robot that serves no channel has none. Constants are folded by
/// sema/constant_folding.h, as in the bundle.
std::vector<HostDocument> exportBtcppXml(const split::SplitProgram& program);

}  // namespace canopy::btcpp
