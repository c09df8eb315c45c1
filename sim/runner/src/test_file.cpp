#include "canopy/sim_runner/test_file.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "canopy/format/duration.h"
#include "canopy/format/spelling.h"
#include "canopy/sim/diagnostics.h"

namespace canopy::sim_runner {
namespace {

namespace fs = std::filesystem;
using Kind = Expectation::Kind;

FilePos posOf(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return {m.line + 1, m.column + 1};
}

std::string withSuggestion(const std::string& name, const std::vector<std::string>& known) {
  const std::string near = format::closestMatch(name, known);
  return near.empty() ? std::string() : fmt::format("did you mean `{}`?", near);
}

/// Reads one file's fields; every problem becomes a diagnostic at the node it is about.
class Reader {
 public:
  Reader(std::string path, std::vector<TestDiagnostic>& diags)
      : path_(std::move(path)), diags_(diags) {}

  void error(const YAML::Node& at, std::string message, std::string note = {}) {
    diags_.push_back(
        {TestDiagnostic::Severity::Error, path_, posOf(at), std::move(message), std::move(note)});
    ok_ = false;
  }
  bool ok() const { return ok_; }

  bool onlyKeys(const YAML::Node& map, const std::vector<std::string>& keys, const char* what) {
    bool good = true;
    for (const auto& kv : map) {
      const std::string key = kv.first.as<std::string>("");
      if (std::find(keys.begin(), keys.end(), key) != keys.end()) continue;
      error(kv.first, fmt::format("unknown key `{}` in {}", key, what), withSuggestion(key, keys));
      good = false;
    }
    return good;
  }

  std::optional<std::string> text(const YAML::Node& n, const char* what) {
    if (!n.IsScalar()) {
      error(n, fmt::format("{} must be a text", what));
      return std::nullopt;
    }
    return n.Scalar();
  }

  /// A time: `30s`, `1.5min`, `250ms` (the one duration syntax, format/duration.h), or a plain
  /// number of seconds.
  std::optional<double> seconds(const YAML::Node& n, const char* what) {
    if (!n.IsScalar()) {
      error(n, fmt::format("{} must be a time such as `30s`", what));
      return std::nullopt;
    }
    const std::string s = n.Scalar();
    char* end = nullptr;
    const double plain = std::strtod(s.c_str(), &end);
    if (!s.empty() && end == s.c_str() + s.size()) {
      if (plain < 0) {
        error(n, fmt::format("{} must not be negative", what));
        return std::nullopt;
      }
      return plain;
    }
    const format::DurationParse d = format::parseDuration(s, format::DurationSyntax::Option);
    if (!d) {
      error(n, fmt::format("{}: {}", what, d.error));
      return std::nullopt;
    }
    return std::chrono::duration<double>(*d.value).count();
  }

  std::optional<double> number(const YAML::Node& n, const char* what) {
    double v = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v)) {
      error(n, fmt::format("{} must be a number", what));
      return std::nullopt;
    }
    return v;
  }

  std::optional<int> integer(const YAML::Node& n, const char* what, int lowest) {
    int v = 0;
    if (!n.IsScalar() || !YAML::convert<int>::decode(n, v) || v < lowest) {
      error(n, fmt::format("{} must be an integer of at least {}", what, lowest));
      return std::nullopt;
    }
    return v;
  }

  std::optional<bool> boolean(const YAML::Node& n, const char* what) {
    bool v = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) {
      error(n, fmt::format("{} must be true or false", what));
      return std::nullopt;
    }
    return v;
  }

  std::optional<format::NodeStatus> status(const YAML::Node& n) {
    const auto s = text(n, "a status");
    if (!s) return std::nullopt;
    static const std::vector<std::string> kNames = {"IDLE", "RUNNING", "SUCCESS", "FAILURE",
                                                    "SKIPPED"};
    static const format::NodeStatus kValues[] = {
        format::NodeStatus::Idle, format::NodeStatus::Running, format::NodeStatus::Success,
        format::NodeStatus::Failure, format::NodeStatus::Skipped};
    for (std::size_t i = 0; i < kNames.size(); ++i) {
      if (kNames[i] == *s) return kValues[i];
    }
    error(n,
          fmt::format("`{}` is not a node status (IDLE, RUNNING, SUCCESS, FAILURE, SKIPPED)", *s),
          withSuggestion(*s, kNames));
    return std::nullopt;
  }

  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::vector<TestDiagnostic>& diags_;
  bool ok_ = true;
};

std::string timeText(double s) {
  return fmt::format("{:g} s", s);
}

bool readExpectation(Reader& r, const YAML::Node& item, Expectation& e) {
  static const std::vector<std::string> kKinds = {"laps",         "reaches",   "order",
                                                  "no_collision", "clearance", "recovery",
                                                  "client_fails", "node",      "root"};
  if (!item.IsMap() || item.size() == 0) {
    r.error(item, "an expectation is a mapping, such as `- reaches: { robot: r1, goal: 2 }`");
    return false;
  }
  const std::string kind = item.begin()->first.as<std::string>("");
  const YAML::Node body = item.begin()->second;
  e.pos = posOf(item.begin()->first);
  if (item.size() != 1) {
    r.error(item, "an expectation has one key, its kind (laps, reaches, order, ...)");
    return false;
  }
  const auto field = [&](const char* key) { return body.IsMap() ? body[key] : YAML::Node(); };
  const auto times = [&]() {
    if (const YAML::Node n = field("within")) e.within = r.seconds(n, "within").value_or(-1);
    if (const YAML::Node n = field("after")) {
      if (e.kind == Kind::ClientFails && n.IsScalar() && !n.Scalar().empty() &&
          std::isalpha(static_cast<unsigned char>(n.Scalar()[0]))) {
        e.after_event = n.Scalar();
      } else {
        e.after = r.seconds(n, "after").value_or(-1);
      }
    }
    if (const YAML::Node n = field("at")) e.at = r.seconds(n, "at").value_or(-1);
  };
  const auto required = [&](const char* key) {
    if (field(key)) return true;
    r.error(item.begin()->first, fmt::format("`{}` needs `{}`", kind, key));
    return false;
  };
  if (kind == "laps") {
    e.kind = Kind::Laps;
    if (body.IsScalar()) {
      e.count = r.integer(body, "laps", 1).value_or(0);
      return r.ok();
    }
    if (!body.IsMap()) {
      r.error(body, "`laps` is a count, or { count: N, within: T, robots: [...] }");
      return false;
    }
    r.onlyKeys(body, {"count", "within", "robots"}, "laps");
    if (!required("count")) return false;
    e.count = r.integer(body["count"], "count", 1).value_or(0);
    if (const YAML::Node robots = body["robots"]) {
      if (!robots.IsSequence()) {
        r.error(robots, "robots must be a list of robot names");
      } else {
        for (const YAML::Node& n : robots) e.robots.push_back(r.text(n, "a robot").value_or(""));
      }
    }
    times();
    return r.ok();
  }
  if (kind == "no_collision") {
    e.kind = Kind::Clearance;
    if (body.IsScalar() && !r.boolean(body, "no_collision").value_or(false)) {
      r.error(body, "`no_collision: true` is the only form (leave it out to allow collisions)");
    }
    return r.ok();
  }
  if (!body.IsMap()) {
    r.error(body, fmt::format("`{}` takes a mapping of its fields", kind));
    return false;
  }
  if (kind == "reaches") {
    e.kind = Kind::Reaches;
    r.onlyKeys(body, {"robot", "goal", "within", "after"}, "reaches");
    if (!required("robot") || !required("goal")) return false;
    e.robot = r.text(body["robot"], "robot").value_or("");
    const YAML::Node goal = body["goal"];
    if (goal.IsSequence()) {
      if (goal.size() != 2) {
        r.error(goal, "a goal is an index into the program's goals, or a position [x, y]");
      } else {
        e.pose = std::pair{r.number(goal[0], "x").value_or(0), r.number(goal[1], "y").value_or(0)};
      }
    } else {
      e.goal = r.integer(goal, "goal", 0).value_or(-1);
    }
  } else if (kind == "order") {
    e.kind = Kind::Order;
    r.onlyKeys(body, {"robot", "goals"}, "order");
    if (!required("robot") || !required("goals")) return false;
    e.robot = r.text(body["robot"], "robot").value_or("");
    if (!body["goals"].IsSequence() || body["goals"].size() == 0) {
      r.error(body["goals"], "goals must be a non-empty list of goal indices");
    } else {
      for (const YAML::Node& n : body["goals"])
        e.goals.push_back(r.integer(n, "goal", 0).value_or(0));
    }
  } else if (kind == "clearance") {
    e.kind = Kind::Clearance;
    r.onlyKeys(body, {"min"}, "clearance");
    if (!required("min")) return false;
    e.distance = r.number(body["min"], "min").value_or(-1);
    if (e.distance < 0) r.error(body["min"], "min must be a distance in metres, at least 0");
  } else if (kind == "recovery") {
    e.kind = Kind::Recovery;
    r.onlyKeys(body, {"robot", "node", "never", "within"}, "recovery");
    if (!required("robot")) return false;
    e.robot = r.text(body["robot"], "robot").value_or("");
    if (body["node"]) e.node = r.text(body["node"], "node").value_or("");
    if (body["never"]) e.never = r.boolean(body["never"], "never").value_or(false);
  } else if (kind == "client_fails") {
    e.kind = Kind::ClientFails;
    r.onlyKeys(body, {"channel", "within", "after"}, "client_fails");
    if (!required("channel") || !required("within") || !required("after")) return false;
    e.channel = r.text(body["channel"], "channel").value_or("");
  } else if (kind == "node") {
    e.kind = Kind::NodeStatus;
    r.onlyKeys(body, {"host", "path", "status", "at", "never"}, "node");
    if (!required("host") || !required("path")) return false;
    e.host = r.text(body["host"], "host").value_or("");
    e.node = r.text(body["path"], "path").value_or("");
    if (body["never"]) {
      e.never = true;
      e.status = r.status(body["never"]).value_or(format::NodeStatus::Idle);
      if (body["status"] || body["at"]) {
        r.error(body["never"], "`never: STATUS` stands alone: drop `status` and `at`");
      }
    } else {
      if (!required("status") || !required("at")) return false;
      e.status = r.status(body["status"]).value_or(format::NodeStatus::Idle);
    }
  } else if (kind == "root") {
    e.kind = Kind::Root;
    r.onlyKeys(body, {"host", "status"}, "root");
    if (!required("host") || !required("status")) return false;
    e.host = r.text(body["host"], "host").value_or("");
    e.status = r.status(body["status"]).value_or(format::NodeStatus::Idle);
  } else {
    r.error(item.begin()->first, fmt::format("unknown expectation `{}`", kind),
            withSuggestion(kind, kKinds));
    return false;
  }
  times();
  return r.ok();
}

std::string describe(const Expectation& e) {
  const std::string within = e.within >= 0 ? " within " + timeText(e.within) : "";
  switch (e.kind) {
    case Kind::Laps:
      return fmt::format(
          "{} complete{} {} lap{}{}",
          e.robots.empty() ? "every robot" : fmt::format("{}", fmt::join(e.robots, ", ")),
          e.robots.size() == 1 ? "s"
          : e.robots.empty()   ? "s"
                               : "",
          e.count, e.count == 1 ? "" : "s", within);
    case Kind::Reaches:
      return fmt::format("{} reaches {}{}{}", e.robot,
                         e.pose ? fmt::format("({:g}, {:g})", e.pose->first, e.pose->second)
                                : fmt::format("goal {}", e.goal),
                         e.after >= 0 ? " after " + timeText(e.after) : "", within);
    case Kind::Order:
      return fmt::format("{} reaches goals {} in this order", e.robot, fmt::join(e.goals, ", "));
    case Kind::Clearance:
      return e.distance < 0 ? std::string("no collision")
                            : fmt::format("no two robots closer than {:g} m", e.distance);
    case Kind::Recovery:
      return fmt::format("a recovery{} {} on {}{}", e.node.empty() ? "" : " `" + e.node + "`",
                         e.never ? "never runs" : "runs", e.robot, e.never ? "" : within);
    case Kind::ClientFails:
      return fmt::format("the planner's client of {} fails within {} of {}", e.channel,
                         timeText(e.within),
                         e.after_event.empty() ? timeText(e.after) : e.after_event);
    case Kind::NodeStatus:
      return e.never ? fmt::format("{} {} is never {}", e.host, e.node, toString(e.status))
                     : fmt::format("{} {} is {} at {}", e.host, e.node, toString(e.status),
                                   timeText(e.at));
    case Kind::Root:
      return fmt::format("{}'s root is {} at the end", e.host, toString(e.status));
  }
  return "?";
}

/// The test file with every line blanked but its top-level `events:` block: a scenario whose
/// events keep their lines and columns, for the scenario reader and its diagnostics.
std::string eventsOnly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line, out;
  bool inside = false;
  while (std::getline(in, line)) {
    const bool top_level = !line.empty() && line[0] != ' ' && line[0] != '\t' && line[0] != '#';
    if (top_level) inside = line.starts_with("events:");
    if (inside) out += line;
    out += '\n';
  }
  return out;
}

std::string resolve(const std::string& test_path, const std::string& relative) {
  return (fs::path(test_path).parent_path() / relative).lexically_normal().string();
}

}  // namespace

std::string renderDiagnostic(const TestDiagnostic& d, const std::string& source) {
  sim::Diagnostic out;
  out.severity =
      d.severity == TestDiagnostic::Severity::Error ? sim::Severity::Error : sim::Severity::Warning;
  out.code = d.code;
  out.file = d.file;
  out.mark = {d.pos.line, d.pos.column};
  out.message = d.message;
  std::istringstream lines(source);
  std::string line;
  for (int i = 1; std::getline(lines, line); ++i) {
    if (i == d.pos.line) {
      out.source_line = line;
      break;
    }
  }
  if (!d.note.empty()) out.notes.push_back({{}, {}, 1, {}, d.note});
  return sim::renderDiagnostic(out);
}

bool readTestFile(const std::string& path, TestFile& out, std::vector<TestDiagnostic>& diags) {
  out.path = path;
  out.name = fs::path(path).filename().string();
  if (const auto dot = out.name.find(".test.yaml"); dot != std::string::npos) out.name.resize(dot);
  Reader r(path, diags);
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    diags.push_back({TestDiagnostic::Severity::Error, path, {1, 1}, "cannot read the file", {}});
    return false;
  } catch (const YAML::Exception& e) {
    diags.push_back(
        {TestDiagnostic::Severity::Error, path, {e.mark.line + 1, e.mark.column + 1}, e.msg, {}});
    return false;
  }
  if (!root.IsMap()) {
    r.error(root, "a test file is a mapping: program, world, duration, expect, ...");
    return false;
  }
  r.onlyKeys(root,
             {"test", "program", "world", "scenario", "events", "seed", "duration", "laps",
              "plugins", "expect"},
             "a test file");
  if (const YAML::Node n = root["test"]) out.name = r.text(n, "test").value_or(out.name);
  if (const YAML::Node n = root["program"]) {
    out.program = resolve(path, r.text(n, "program").value_or(""));
  } else {
    // The one .task file beside the test or in the folder above it.
    for (const fs::path& dir :
         {fs::path(path).parent_path(), fs::path(path).parent_path().parent_path()}) {
      std::vector<std::string> found;
      std::error_code ec;
      for (const auto& entry : fs::directory_iterator(dir.empty() ? "." : dir, ec)) {
        if (entry.path().extension() == ".task") found.push_back(entry.path().string());
      }
      if (found.size() == 1) {
        out.program = fs::path(found[0]).lexically_normal().string();
        break;
      }
    }
    if (out.program.empty()) {
      r.error(root,
              "no `program:`, and there is not exactly one .task file beside the test or in "
              "the folder above it");
    }
  }
  if (const YAML::Node n = root["world"]) {
    out.world = resolve(path, r.text(n, "world").value_or(""));
  } else if (!out.program.empty()) {
    out.world = (fs::path(out.program).parent_path() / "world.yaml").lexically_normal().string();
  }
  if (root["scenario"] && root["events"]) {
    r.error(root["events"], "give `scenario:` (a file) or `events:` (inline), not both");
  }
  try {
    if (const YAML::Node n = root["scenario"]) {
      out.scenario_path = resolve(path, r.text(n, "scenario").value_or(""));
      out.scenario = sim::loadScenario(out.scenario_path);
    } else if (root["events"]) {
      out.scenario_path = path;
      out.scenario = sim::parseScenario(eventsOnly(path), path);
    }
  } catch (const std::exception& e) {
    r.error(root["scenario"] ? root["scenario"] : root["events"], e.what());
  }
  if (const YAML::Node n = root["seed"]) {
    const auto seed = r.number(n, "seed");
    if (seed && (*seed < 0 || *seed > 4294967295.0 || *seed != std::floor(*seed))) {
      r.error(n, "seed must be an integer from 0 to 2^32-1");
    } else if (seed) {
      out.seed = static_cast<std::uint32_t>(*seed);
      out.seed_given = true;
    }
  }
  if (const YAML::Node n = root["duration"]) {
    out.duration = r.seconds(n, "duration").value_or(0);
    if (out.duration <= 0 && r.ok()) r.error(n, "duration must be above 0");
  } else {
    r.error(root, "a test needs `duration:`, the longest it may run (simulated time)");
  }
  if (const YAML::Node n = root["laps"]) out.laps = r.integer(n, "laps", 1).value_or(0);
  if (const YAML::Node n = root["plugins"]) {
    if (!n.IsSequence()) {
      r.error(n, "plugins must be a list of node plugin files (.so)");
    } else {
      for (const YAML::Node& p : n)
        out.plugins.push_back(resolve(path, r.text(p, "a plugin").value_or("")));
    }
  }
  const YAML::Node expect = root["expect"];
  if (!expect || !expect.IsSequence() || expect.size() == 0) {
    r.error(expect ? expect : root, "a test needs `expect:`, a list of what must happen");
    return false;
  }
  for (const YAML::Node& item : expect) {
    Expectation e;
    if (readExpectation(r, item, e)) {
      e.text = describe(e);
      out.expectations.push_back(std::move(e));
    }
  }
  return r.ok();
}

bool checkTestFile(TestFile& file, const TestSubject& subject, std::vector<TestDiagnostic>& diags) {
  bool ok = true;
  const auto error = [&](const Expectation& e, const char* code, std::string message,
                         std::string note = {}) {
    diags.push_back({TestDiagnostic::Severity::Error, file.path, e.pos, std::move(message),
                     std::move(note), code});
    ok = false;
  };
  const auto known = [&](const Expectation& e, const std::string& name,
                         const std::vector<std::string>& names, const char* what) {
    if (std::find(names.begin(), names.end(), name) != names.end()) return true;
    error(e, "T0002", fmt::format("unknown {} `{}`", what, name), withSuggestion(name, names));
    return false;
  };
  const auto in_run = [&](const Expectation& e, double t, const char* what) {
    if (t <= file.duration) return true;
    error(e, "T0003",
          fmt::format("{} {} is after the run's end ({})", what, timeText(t),
                      timeText(file.duration)));
    return false;
  };
  const auto goal_known = [&](const Expectation& e, int goal) {
    if (subject.goal_count == 0) {
      error(e, "T0004",
            "the program has no `const goals: Pose2D[]` whose indices a test could name");
      return false;
    }
    if (goal >= 0 && static_cast<std::size_t>(goal) < subject.goal_count) return true;
    error(e, "T0002",
          fmt::format("goal {} does not exist: the program's goals are 0 to {}", goal,
                      subject.goal_count - 1));
    return false;
  };
  for (Expectation& e : file.expectations) {
    if (e.within >= 0) in_run(e, e.within, "within");
    if (e.at >= 0) in_run(e, e.at, "at");
    if (e.after >= 0) in_run(e, e.after, "after");
    switch (e.kind) {
      case Kind::Laps:
        for (const std::string& r : e.robots) known(e, r, subject.robots, "robot");
        if (subject.goal_count == 0) {
          error(e, "T0004",
                "laps can never be counted: the program has no `const goals: Pose2D[]`");
        }
        break;
      case Kind::Reaches:
        known(e, e.robot, subject.robots, "robot");
        if (!e.pose) goal_known(e, e.goal);
        if (e.after >= 0 && e.within >= 0 && e.within <= e.after) {
          error(e, "T0004",
                fmt::format("can never be decided: `within` {} is not after `after` {}",
                            timeText(e.within), timeText(e.after)));
        }
        break;
      case Kind::Order:
        known(e, e.robot, subject.robots, "robot");
        for (int g : e.goals) goal_known(e, g);
        break;
      case Kind::Clearance:
        if (subject.robots.size() < 2) {
          error(e, "T0004", "can never be decided: the run has fewer than two robots");
        }
        break;
      case Kind::Recovery: {
        if (!known(e, e.robot, subject.robots, "robot")) break;
        const auto it = std::find_if(subject.recoveries.begin(), subject.recoveries.end(),
                                     [&](const auto& r) { return r.first == e.robot; });
        if (it == subject.recoveries.end() || it->second.empty()) {
          error(e, "T0004",
                fmt::format("can never be decided: {}'s tree has no recovery", e.robot));
          break;
        }
        if (!e.node.empty() &&
            std::none_of(it->second.begin(), it->second.end(), [&](const std::string& p) {
              return p.find(e.node) != std::string::npos;
            })) {
          error(e, "T0002", fmt::format("no recovery of {} matches `{}`", e.robot, e.node),
                withSuggestion(e.node, it->second));
        }
        break;
      }
      case Kind::ClientFails: {
        known(e, e.channel, subject.channels, "channel of the planner");
        if (e.after_event.empty()) break;
        // `power_off r3`, `power_on r3`: the first such event of the scenario.
        std::istringstream words(e.after_event);
        std::string type, robot;
        words >> type >> robot;
        if ((type != "power_off" && type != "power_on") || robot.empty()) {
          error(e, "T0001",
                fmt::format("`after: {}` is a time or `power_off ROBOT` / `power_on ROBOT`",
                            e.after_event));
          break;
        }
        if (!known(e, robot, subject.robots, "robot")) break;
        bool found = false;
        if (file.scenario) {
          for (const sim::ScenarioEvent& ev : file.scenario->events) {
            const bool off = ev.type == sim::ScenarioEvent::Type::PowerOff;
            const bool on = ev.type == sim::ScenarioEvent::Type::PowerOn;
            if (ev.robot == robot && ((off && type == "power_off") || (on && type == "power_on"))) {
              e.after = std::chrono::duration<double>(ev.at).count();
              found = true;
              break;
            }
          }
        }
        if (!found) {
          error(e, "T0004",
                fmt::format("can never be decided: the scenario has no {} event for {}", type,
                            robot));
        } else {
          in_run(e, e.after + e.within, "the end of the window,");
        }
        break;
      }
      case Kind::NodeStatus:
      case Kind::Root: {
        if (!known(e, e.host, subject.hosts, "host")) break;
        if (e.kind == Kind::Root) break;
        const auto it = std::find_if(subject.node_paths.begin(), subject.node_paths.end(),
                                     [&](const auto& h) { return h.first == e.host; });
        const std::vector<std::string>& paths = it->second;
        const auto node = std::find(paths.begin(), paths.end(), e.node);
        if (node == paths.end()) {
          error(e, "T0002", fmt::format("{}'s tree has no node `{}`", e.host, e.node),
                withSuggestion(e.node, paths));
          break;
        }
        e.node_index = static_cast<std::uint32_t>(node - paths.begin());
        break;
      }
    }
  }
  return ok;
}

}  // namespace canopy::sim_runner
