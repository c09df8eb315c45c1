#pragma once

/// The differential check of one generated program (docs/semantics.md, "Split equivalence"):
/// compile the unsplit and the split source through the real front end and backend, run the
/// unsplit planner tree alone and the split trees joined by InProcessActionChannels on one
/// MockClock (each host ticking at its own period), and compare the root's final status and
/// the node events (start, end with its status, halt) of every labelled program node, up to
/// the reordering the equivalence allows.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "canopy/format/status.h"
#include "canopy/format/tree_spec.h"
#include "program_generator.h"

namespace canopy::differential {

/// One event of a program node: `<identity>:<what>`, what = B (started), S F K (ended with
/// that status) or H (halted). The identity is the labels from the root down to the node.
struct NodeEvent {
  std::vector<std::string> identity;
  char what = 'B';
  std::string text() const;
};

/// Compiles `source` (the scripted nodes declared by the manifest at `manifest_path`) to a
/// bundle and returns each host's tree; the planner's first. Throws std::runtime_error with
/// the diagnostics when the program is rejected.
std::vector<format::TreeSpec> compileToTrees(const std::string& source,
                                             const std::string& manifest_path);

/// Identity of every node of `trees` (the split hosts, planner first), empty for nodes that
/// are not program nodes (clients, servers, unlabelled helpers). A robot's nodes continue
/// the identity of the planner-side client of their channel.
std::vector<std::vector<std::vector<std::string>>> identities(
    const std::vector<format::TreeSpec>& trees);

/// The canonical form of an event sequence: inside each run of a concurrent `parallel all`,
/// the events of children with a cut below them are moved after the others, child by child.
/// Two runs are split-equivalent iff their canonical forms are equal.
std::vector<std::string> canonical(const std::vector<NodeEvent>& events,
                                   const std::map<std::string, LabelInfo>& labels);

/// Compiles `source` and writes its bundle to `dir`; returns the hosts' trees (planner first).
std::vector<format::TreeSpec> writeSplitBundle(const std::string& source,
                                               const std::string& manifest_path,
                                               const std::string& dir);

/// The node events of transition logs (engine/transition_log.h) of the hosts of `trees`
/// (planner first; each log names its host): a start when a node leaves IDLE, an end when it
/// reaches SUCCESS / FAILURE / SKIPPED, a halt when it goes from RUNNING to IDLE. Ticks that
/// change nothing leave no record, so this sees one event less than the observer only when a
/// finished node is ticked again to the same status without being reset.
/// The logs are merged in causal order (engine::TraceSet: a tick that took in a goal or a reply
/// after the other host's tick that sent it, by time otherwise). With `order`, also how many
/// receipts were matched to their send, and how many of those were stamped before it.
struct MergeOrder {
  std::size_t matched = 0;
  std::size_t stamped_before_send = 0;
};
std::vector<NodeEvent> eventsFromLogs(const std::vector<std::string>& log_files,
                                      const std::vector<format::TreeSpec>& trees,
                                      MergeOrder* order = nullptr);

/// Runs one tree alone at its period on a mock clock, writing a transition log to `log_file`.
/// Returns the root's final status (RUNNING if it did not finish in `max_ticks`).
format::NodeStatus runLogged(const format::TreeSpec& tree, const std::string& log_file,
                             std::int64_t max_ticks);

struct RunResult {
  std::vector<NodeEvent> events;
  format::NodeStatus root = format::NodeStatus::Idle;
  std::int64_t planner_ticks = 0;
  std::int64_t end_ns = 0;
  std::vector<std::string> diagnostics;
  bool finished = false;
  /// The planner variables `v<k>` of the program at the end, as ints; an int array `w<k>` as
  /// `len(w<k>)` and `w<k>[i]`.
  std::map<std::string, std::int64_t> variables;
};

/// Runs the hosts' trees joined by in-process channels until the planner's root finishes.
/// `robots_first` ticks robots before the planner when their ticks fall at the same time.
RunResult runHosts(const std::vector<format::TreeSpec>& trees, bool robots_first,
                   std::int64_t max_planner_ticks);

struct CaseOutcome {
  bool ok = true;
  bool skipped = false;  ///< The unsplit program did not finish in the tick budget.
  std::string report;    ///< On failure: what differed, the program, both traces.
};

/// `compare_variables`: also require the planner variables to end with the same values (not
/// part of split equivalence, which observes variables only through the nodes that read them).
CaseOutcome checkProgram(const GeneratedProgram& program, const std::string& manifest_path,
                         bool verbose, bool compare_variables = false);

}  // namespace canopy::differential
