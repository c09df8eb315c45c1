#pragma once

/// Random `.task` programs for the differential test (docs/semantics.md, "Split equivalence").
///
/// A generated program has a fleet of a planner and 1-3 robots (each of its own robot type, so
/// each has its own tick period), planner variables, robot tree templates `T<k>(a: int, out b:
/// int) on robot` (with `array_arguments`, also `xs: int[], out ys: int[]`), and a `main` built
/// from every composite, decorator and leaf of the language, with scripted leaves (engine/testing)
/// whose outcomes and running times are their scripts. Every node carries a doc comment `/// n<k>`,
/// its label: the backend copies it into the lowered trees, so the checker can tell which node of
/// which tree is which program node.
///
/// It is printed twice: `split_source` places nodes on robots (`r1.T2(...)`, `r2.ScriptedAction
/// (...)`, templates `on robot`), `unsplit_source` is the same program with every node on the
/// planner (no robot qualifiers, templates as planner trees). The generator stays inside the
/// class of programs for which split equivalence is defined (see semantics.md): a node whose
/// result depends on how long a child keeps RUNNING (reactive nodes, Parallel, pipeline,
/// while, timeout) never has a child on another host than itself, time-based nodes never run
/// on a robot, concurrent branches never share a variable, and robots have no recovery tree.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace canopy::differential {

/// What the checker needs to know about one labelled node.
struct LabelInfo {
  std::string kind;  ///< "sequence", "parallel all", "ScriptedAction", "r1.T2", ...
  /// A `parallel all` whose children do not all stay on its host: events of different
  /// children commute (see semantics.md). `remote_children[i]` says child i has a cut below it.
  bool concurrent = false;
  std::vector<std::string> children;  ///< Child labels, in order.
  std::vector<bool> remote_children;
};

struct GeneratorOptions {
  int max_depth = 4;
  int max_nodes = 28;
  /// Concurrent branches of a `parallel all` use different robots. Off, two branches may run
  /// goals on one robot at once (see the report of tests/differential: a failing goal then
  /// fails the robot's other goal).
  bool one_robot_per_branch = true;
  /// Robot templates write their output before anything can fail. Off, a template may end
  /// without writing `b` (the split then writes the server's stale value back).
  bool templates_write_outputs = true;
  /// Robot-side code may return SKIPPED (K in scripts, `once`). Templates whose body may be
  /// skipped are not called under a concurrent `parallel all`.
  bool remote_skipped = false;
  /// A template call may bind its input and its output to the same planner variable. Off by
  /// default: unsplit, the input aliases the variable and sees the output's writes; split, the
  /// input is the value sent with the goal.
  bool aliased_arguments = false;
  /// Array values: templates take `xs: int[], out ys: int[]` too, the planner has array
  /// variables `w<k>` beside the constants `c0..c2`, and leaves check and assign them whole.
  /// With `aliased_arguments`, a call may bind `xs` and `ys` to one array variable: `xs` is
  /// the array at the call, copied both unsplit (`enter`) and split (the command).
  bool array_arguments = false;
  /// `timeout`, `delay`, `throttle` and `Wait` on the planner. Off for runs whose hosts also
  /// tick on wake-ups (agents): a tick-counted leaf then races a deadline.
  bool time_nodes = true;
};

struct GeneratedProgram {
  std::uint64_t seed = 0;
  std::string split_source;
  std::string unsplit_source;
  std::map<std::string, LabelInfo> labels;
  int robots = 0;
};

GeneratedProgram generateProgram(std::uint64_t seed, const GeneratorOptions& options = {});

}  // namespace canopy::differential
