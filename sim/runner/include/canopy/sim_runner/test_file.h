#pragma once

/// A `canopy test` file (`*.test.yaml`, docs/testing.md): which program runs on which world,
/// with which scenario events, for how long, and what must happen. Reading a file checks it
/// against the program and the world: an unknown robot, goal, host, channel or node path, a time
/// outside the run, or an expectation that can never be decided is an error at its line and
/// column, with a suggestion when a known name is close.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "canopy/format/status.h"
#include "canopy/sim/scenario.h"

namespace canopy::sim_runner {

/// Where something is in a test file (1-based).
struct FilePos {
  int line = 0;
  int column = 0;
};

/// A problem of a test file. Codes (docs/testing.md): T0001 a malformed file, T0002 an unknown
/// name, T0003 a time outside the run, T0004 an expectation that can never be decided; the
/// scenario's own problems keep their S codes (docs/simulator.md).
struct TestDiagnostic {
  enum class Severity { Error, Warning };
  Severity severity = Severity::Error;
  std::string file;
  FilePos pos;
  std::string message;
  std::string note;  ///< "did you mean `r3`?", or empty.
  std::string code = "T0001";
};

/// `file:line:col: error[T0002]: message`, the source line and a caret under the column, then
/// the note: the simulator's diagnostics' layout (sim/diagnostics.h), which it renders.
std::string renderDiagnostic(const TestDiagnostic& d, const std::string& source);

/// One thing that must happen (or must not). Each is decided as the run goes: it passes, or it
/// breaks at a simulated time with what was seen instead.
struct Expectation {
  enum class Kind {
    Laps,         ///< every robot (or `robots`) completes `count` laps, within `within`
    Reaches,      ///< `robot` reaches goal `goal` (after `after`, within `within`)
    Order,        ///< `robot`'s first goals reached are `goals`, in this order
    Clearance,    ///< no two robots closer than `distance` (centres), or than their radii
    Recovery,     ///< a recovery runs on `robot` (matching `node`) within `within`, or `never`
    ClientFails,  ///< the planner's client of `channel` fails within `within` of `after_event`
    NodeStatus,   ///< node `path` of `host` is in `status` at `at`, or `never` in it
    Root,         ///< `host`'s root is in `status` when the run ends
  };
  Kind kind = Kind::Laps;
  FilePos pos;
  std::string text;  ///< How the report names it: "every robot completes 2 laps within 150 s".

  std::vector<std::string> robots;  ///< Laps: empty means every robot.
  int count = 0;
  std::string robot;
  int goal = -1;
  /// Reaches: a pose (x, y) instead of a goal index, for programs without `const goals`.
  std::optional<std::pair<double, double>> pose;
  std::vector<int> goals;
  double distance = -1;  ///< Clearance: -1 means the radii sum (no collision).
  std::string node;      ///< Recovery: a path or part of one ("" any); NodeStatus: a path.
  bool never = false;
  std::string channel;
  std::string host;
  format::NodeStatus status = format::NodeStatus::Idle;
  double at = -1, after = -1, within = -1;  ///< Simulated seconds; -1: not given.
  /// ClientFails: the scenario event the time counts from ("power_off r3"), resolved to `after`.
  std::string after_event;
  std::uint32_t node_index = 0;  ///< NodeStatus: resolved against the host's tree.
};

struct TestFile {
  std::string path;
  std::string name;  ///< `test:`, else the file's stem.
  std::string program, world, scenario_path;
  std::optional<sim::Scenario> scenario;  ///< `events:` of its own, or the scenario file's.
  std::vector<std::string> plugins;
  std::uint32_t seed = 1;
  bool seed_given = false;
  double duration = 0;  ///< Simulated seconds.
  int laps = 0;         ///< Stop after every robot completed this many laps (0: at `duration`).
  std::vector<Expectation> expectations;
};

/// Reads the file's own fields (the program, world and events it names, the expectations as
/// written). Returns false with diagnostics on a malformed file.
bool readTestFile(const std::string& path, TestFile& out, std::vector<TestDiagnostic>& diags);

/// What the names in a test file are checked against: the compiled program and the world.
struct TestSubject {
  std::vector<std::string> robots;    ///< The world's robots (the program's and those that join).
  std::vector<std::string> hosts;     ///< Robots and the planner.
  std::size_t goal_count = 0;         ///< The patrol's `const goals`.
  std::vector<std::string> channels;  ///< The planner's client channels (`/r1/navigate`).
  /// Per host, its tree's node paths (index = node).
  std::vector<std::pair<std::string, std::vector<std::string>>> node_paths;
  /// Robots with a recovery (a recovery tree or a `recovery` node), and their recovery paths.
  std::vector<std::pair<std::string, std::vector<std::string>>> recoveries;
};

/// Resolves and checks the expectations against the subject (names, node paths, times within
/// the run, decidability). Returns false when there are errors.
bool checkTestFile(TestFile& file, const TestSubject& subject, std::vector<TestDiagnostic>& diags);

}  // namespace canopy::sim_runner
