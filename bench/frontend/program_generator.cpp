#include "program_generator.h"

#include <fmt/format.h>

#include <algorithm>
#include <iterator>
#include <vector>

namespace canopy::bench {
namespace {

/// Lines per generated unit (one action, one condition, one robot tree and
/// one planner tree); used only to size the fleet.
constexpr std::size_t kLinesPerUnit = 60;

class ProgramWriter {
 public:
  explicit ProgramWriter(std::size_t target_lines) : target_(target_lines) {}

  std::string write() {
    std::size_t units = std::max<std::size_t>(1, target_ / kLinesPerUnit);
    robots_ = std::clamp<std::size_t>(units / 4, 1, 64);
    header();
    for (std::size_t u = 0; lines_ < target_ || u == 0; ++u) unit(u);
    mainTree();
    return std::move(out_);
  }

 private:
  template <typename... Args>
  void line(fmt::format_string<Args...> f, Args&&... args) {
    fmt::format_to(std::back_inserter(out_), f, std::forward<Args>(args)...);
    out_ += '\n';
    ++lines_;
  }

  void header() {
    line("/// A generated fleet program for the front-end benchmark: every unit");
    line("/// declares its nodes, a robot tree that uses them and a planner tree");
    line("/// that sends a robot to run it.");
    line("import std.nav;");
    line("");
    line("type Cargo;");
    line("const base_speed: float = 0.5 * 2.0 + 0.25;");
    line("const grace: duration = 1.5s + 250ms;");
    line("const waypoints: Pose2D[] = [");
    for (std::size_t i = 0; i < 8; ++i) {
      line("  Pose2D({}.0, {}.5, {}),", i + 1, (i * 3) % 7, i % 2 ? "1.57" : "0.0");
    }
    line("];");
    line("var laps: int = 0;");
    line("");
    line("fleet {{");
    line("  planner tpu {{ tick = 100ms; }}");
    line("  robot type Turtle {{ tick = 50ms; }}");
    std::string names;
    for (std::size_t r = 0; r < robots_; ++r) names += fmt::format("{}r{}", r ? ", " : "", r);
    line("  robot {}: Turtle;", names);
    line("}}");
    line("");
  }

  void unit(std::size_t u) {
    std::size_t robot = u % robots_;
    line("/// Picks up cargo at a station; fails when the gripper slips.");
    line("action Pick{}(in station: int, in grip: float = 1.0, out cargo: Cargo) on robot;", u);
    line("/// Succeeds while the load on the gripper is below `limit`.");
    line("condition Holding{}(in cargo: Cargo, in limit: float = 0.8) on robot;", u);
    line("");
    line("/// Unit {}: fetch from a station and bring it back, with recovery.", u);
    line("tree Fetch{}(goal: Pose2D, station: int, tries: int = 3) on Turtle {{", u);
    line("  var path: Path;");
    line("  var cargo: Cargo;");
    line("  var attempts: int = tries * 2 + station % 5;");
    line("  // Plan first; a failed plan clears the global costmap once.");
    line("  recovery(retries = 1) {{");
    line("    retry({}) ComputePathToPose(goal = goal, path -> path);", 2 + u % 3);
    line("    ClearCostmap(map = \"global\");");
    line("  }}");
    line("  reactive sequence {{");
    line("    invert IsBatteryLow(threshold = 0.15 + 0.05 * {});", u % 4);
    line("    timeout(2min) FollowPath(path = path);");
    line("  }}");
    line("  fallback {{");
    line("    sequence {{");
    line("      Pick{}(station = station, grip = base_speed * 1.5, cargo -> cargo);", u);
    line("      Holding{}(cargo = cargo, limit = 0.5);", u);
    line("    }}");
    line("    /* The gripper slipped: back up, look around, try again. */");
    line("    sequence {{");
    line("      BackUp();");
    line("      Spin(angle = 3.14 / 2.0);");
    line("      delay(500ms) Wait(grace);");
    line("    }}");
    line("  }}");
    line("  if IsBatteryLow(threshold = 0.2) {{");
    line("    BackUp();");
    line("  }} else if attempts > 4 && station != {} {{", u % 9);
    line("    Spin(angle = -1.57);");
    line("  }} else {{");
    line("    force success ClearCostmap(map = \"local\");");
    line("  }}");
    line("  attempts = (attempts + 1) % 7;");
    line("}}");
    line("");
    line("/// Sends r{} to station {} and counts the lap.", robot, u % 16);
    line("tree Round{}() {{", u);
    line("  var start: int = {};", u % 8);
    line("  sequence {{");
    line("    r{}.Fetch{}(goal = waypoints[start], station = {}, tries = 2);", robot, u, u % 16);
    line("    laps = laps + 1;");
    line("    check laps >= 0 || len(waypoints) == 8;");
    line("  }}");
    line("}}");
    line("");
    rounds_.push_back(u);
  }

  /// The planner root runs the rounds in parallel groups of eight.
  void mainTree() {
    line("tree main() {{");
    line("  repeat {{");
    for (std::size_t i = 0; i < rounds_.size(); i += 8) {
      line("    parallel all {{");
      for (std::size_t j = i; j < std::min(i + 8, rounds_.size()); ++j) line("      Round{}();", j);
      line("    }}");
    }
    line("  }}");
    line("}}");
  }

  std::size_t target_;
  std::size_t robots_ = 1;
  std::size_t lines_ = 0;
  std::vector<std::size_t> rounds_;
  std::string out_;
};

}  // namespace

std::string generateProgram(std::size_t target_lines) {
  return ProgramWriter(target_lines).write();
}

}  // namespace canopy::bench
