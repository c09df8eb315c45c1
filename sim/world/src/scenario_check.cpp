#include "canopy/sim/scenario_check.h"

#include <fmt/format.h>

#include <map>

#include "canopy/format/spelling.h"

namespace canopy::sim {

namespace {

std::string seconds(std::chrono::nanoseconds t) {
  return fmt::format("{:g} s", std::chrono::duration<double>(t).count());
}

/// Columns of the YAML scalar that starts at `column` of `line`: a quoted one to its closing
/// quote, a plain one to the next separator of a flow collection, space or comment.
std::size_t scalarWidth(const std::string& line, int column) {
  const auto begin = static_cast<std::size_t>(std::max(column, 1) - 1);
  if (begin >= line.size()) return 1;
  std::size_t end = begin + 1;
  if (line[begin] == '"' || line[begin] == '\'') {
    while (end < line.size() && line[end] != line[begin]) ++end;
    return std::min(end + 1, line.size()) - begin;
  }
  while (end < line.size() && std::string_view(",}] \t#").find(line[end]) == std::string::npos) {
    ++end;
  }
  return end - begin;
}

class Checker {
 public:
  Checker(const WorldConfig& world, const Scenario& scenario, std::string planner)
      : world_(world), scenario_(scenario), planner_(std::move(planner)) {
    for (const auto& [name, robot] : world.robots) robots_.push_back(name);
  }

  std::vector<Diagnostic> run(std::chrono::nanoseconds run_end) {
    for (const ScenarioEvent& e : scenario_.events) {
      if (e.at > run_end) {
        report(Severity::Warning, "S0006", e.at_mark,
               fmt::format("this {} at {} comes after the run's end ({}); it never happens",
                           toString(e.type), seconds(e.at), seconds(run_end)));
      }
      switch (e.type) {
        case ScenarioEvent::Type::ObstacleAdd:
          present_[e.obstacle.id] = &e;
          break;
        case ScenarioEvent::Type::ObstacleRemove:
          remove(e);
          break;
        case ScenarioEvent::Type::Battery:
          knownRobot(e);
          break;
        case ScenarioEvent::Type::PowerOff:
          if (isPlanner(e) || knownRobot(e)) powerOff(e);
          break;
        case ScenarioEvent::Type::PowerOn:
          if (isPlanner(e) || knownRobot(e)) powerOn(e);
          break;
        case ScenarioEvent::Type::Network:
          // Without a robot it is the whole fleet's; the planner's link is the planner's.
          if (!e.robot.empty() && !isPlanner(e)) knownRobot(e);
          break;
      }
    }
    return sortDiagnostics(std::move(out_));
  }

 private:
  Diagnostic& report(Severity severity, const char* code, const SourceMark& mark,
                     std::string message) {
    Diagnostic& d = out_.emplace_back();
    d.severity = severity;
    d.code = code;
    d.file = scenario_.path;
    d.mark = mark;
    d.source_line = scenario_.line(mark.line);
    d.width = scalarWidth(d.source_line, mark.column);
    d.message = std::move(message);
    return d;
  }
  DiagnosticNote noteAt(const SourceMark& mark, std::string message) const {
    DiagnosticNote n;
    n.file = scenario_.path;
    n.mark = mark;
    n.source_line = scenario_.line(mark.line);
    n.width = scalarWidth(n.source_line, mark.column);
    n.message = std::move(message);
    return n;
  }
  static DiagnosticNote note(std::string message) {
    DiagnosticNote n;
    n.message = std::move(message);
    return n;
  }

  /// The planner may be switched off and on too (`canopy test`, which runs it in process).
  bool isPlanner(const ScenarioEvent& e) const { return !planner_.empty() && e.robot == planner_; }

  /// S0001 for a robot the world does not have.
  bool knownRobot(const ScenarioEvent& e) {
    if (world_.robots.contains(e.robot)) return true;
    Diagnostic& d =
        report(Severity::Error, "S0001", e.robot_mark, fmt::format("unknown robot `{}`", e.robot));
    const std::string near = format::closestMatch(e.robot, robots_);
    if (!near.empty()) {
      d.notes.push_back(note(fmt::format("did you mean `{}`?", near)));
    } else {
      d.notes.push_back(
          note(fmt::format("the robots of {} are {}", world_.path, fmt::join(robots_, ", "))));
    }
    return false;
  }

  void powerOff(const ScenarioEvent& e) {
    const auto [off, fresh] = off_.emplace(e.robot, &e);
    if (fresh) return;
    Diagnostic& d = report(
        Severity::Error, "S0005", e.type_mark,
        fmt::format("power_off of robot `{}` at {}, which is already off", e.robot, seconds(e.at)));
    d.notes.push_back(noteAt(off->second->type_mark,
                             fmt::format("powered off here, at {}", seconds(off->second->at))));
  }

  void powerOn(const ScenarioEvent& e) {
    if (off_.erase(e.robot) > 0) {
      on_again_[e.robot] = &e;
      return;
    }
    Diagnostic& d = report(
        Severity::Error, "S0004", e.type_mark,
        fmt::format("power_on of robot `{}` at {}, which is not off", e.robot, seconds(e.at)));
    if (const auto again = on_again_.find(e.robot); again != on_again_.end()) {
      d.notes.push_back(noteAt(again->second->type_mark,
                               fmt::format("powered on here, at {}", seconds(again->second->at))));
    } else if (const ScenarioEvent* later = firstAfter(e, ScenarioEvent::Type::PowerOff)) {
      d.notes.push_back(noteAt(
          later->type_mark, fmt::format("its power_off comes later, at {}", seconds(later->at))));
    } else {
      d.notes.push_back(
          note(fmt::format("a robot is on from the start; no power_off of `{}` "
                           "comes before this",
                           e.robot)));
    }
  }

  /// S0002 for an id no obstacle_add has, S0003 for one that is not present at the time.
  void remove(const ScenarioEvent& e) {
    const std::string& id = e.obstacle.id;
    if (present_.erase(id) > 0) {
      removed_[id] = &e;
      return;
    }
    if (const auto gone = removed_.find(id); gone != removed_.end()) {
      Diagnostic& d =
          report(Severity::Error, "S0003", e.id_mark,
                 fmt::format("obstacle `{}` is removed at {}, but it is no longer present", id,
                             seconds(e.at)));
      d.notes.push_back(noteAt(gone->second->id_mark,
                               fmt::format("removed here, at {}", seconds(gone->second->at))));
      return;
    }
    if (const ScenarioEvent* add = firstAfter(e, ScenarioEvent::Type::ObstacleAdd)) {
      Diagnostic& d = report(
          Severity::Error, "S0003", e.id_mark,
          fmt::format("obstacle `{}` is removed at {}, before it is added", id, seconds(e.at)));
      d.notes.push_back(noteAt(add->id_mark, fmt::format("added here, at {}", seconds(add->at))));
      return;
    }
    Diagnostic& d =
        report(Severity::Error, "S0002", e.id_mark, fmt::format("unknown obstacle `{}`", id));
    std::vector<std::string> ids;
    for (const ScenarioEvent& other : scenario_.events) {
      if (other.type == ScenarioEvent::Type::ObstacleAdd) ids.push_back(other.obstacle.id);
    }
    const std::string near = format::closestMatch(id, ids);
    d.notes.push_back(near.empty() ? note(fmt::format("no obstacle_add has the id `{}`", id))
                                   : note(fmt::format("did you mean `{}`?", near)));
  }

  /// The first event after `e` (in time order) of `type` about the same robot or obstacle.
  const ScenarioEvent* firstAfter(const ScenarioEvent& e, ScenarioEvent::Type type) const {
    bool after = false;
    for (const ScenarioEvent& other : scenario_.events) {
      if (&other == &e) {
        after = true;
      } else if (after && other.type == type && other.robot == e.robot &&
                 other.obstacle.id == e.obstacle.id) {
        return &other;
      }
    }
    return nullptr;
  }

  const WorldConfig& world_;
  const Scenario& scenario_;
  std::vector<std::string> robots_;
  std::string planner_;
  std::map<std::string, const ScenarioEvent*, std::less<>> present_;   ///< Obstacle: its add.
  std::map<std::string, const ScenarioEvent*, std::less<>> removed_;   ///< Obstacle: its remove.
  std::map<std::string, const ScenarioEvent*, std::less<>> off_;       ///< Robot: its power_off.
  std::map<std::string, const ScenarioEvent*, std::less<>> on_again_;  ///< Robot: its power_on.
  std::vector<Diagnostic> out_;
};

}  // namespace

std::vector<Diagnostic> checkScenario(const WorldConfig& world, const Scenario& scenario,
                                      std::chrono::nanoseconds run_end,
                                      const std::string& planner) {
  return Checker(world, scenario, planner).run(run_end);
}

}  // namespace canopy::sim
