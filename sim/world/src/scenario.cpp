#include "canopy/sim/scenario.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>

#include "yaml_util.h"

namespace canopy::sim {

namespace {

using Reader = detail::YamlReader<ScenarioError>;

struct TypeName {
  ScenarioEvent::Type type;
  const char* name;
};
constexpr TypeName kTypes[] = {{ScenarioEvent::Type::ObstacleAdd, "obstacle_add"},
                               {ScenarioEvent::Type::ObstacleRemove, "obstacle_remove"},
                               {ScenarioEvent::Type::Battery, "battery"},
                               {ScenarioEvent::Type::PowerOff, "power_off"},
                               {ScenarioEvent::Type::PowerOn, "power_on"},
                               {ScenarioEvent::Type::Network, "network"}};

SourceMark markOf(const YAML::Node& node) {
  if (!node) return {};
  const YAML::Mark mark = node.Mark();
  if (mark.is_null()) return {};
  return {mark.line + 1, mark.column + 1};
}

Obstacle readObstacle(const Reader& r, const YAML::Node& e, const std::string& key) {
  Obstacle o;
  if (!e["id"]) r.fail(key + ".id", "missing");
  o.id = r.text(e["id"], key + ".id");
  if (!e["shape"]) r.fail(key + ".shape", "missing (rect or disc)");
  const std::string shape = r.text(e["shape"], key + ".shape");
  if (shape == "rect") {
    r.onlyKeys(e, key, {"at", "type", "id", "shape", "min", "max"});
    if (!e["min"] || !e["max"]) r.fail(key, "a rect needs min and max");
    o.shape = Obstacle::Shape::Rect;
    o.min = r.numbers(e["min"], key + ".min", 2);
    o.max = r.numbers(e["max"], key + ".max", 2);
    if (!(o.min.array() < o.max.array()).all()) r.fail(key + ".max", "must be above min");
  } else if (shape == "disc") {
    r.onlyKeys(e, key, {"at", "type", "id", "shape", "center", "radius"});
    if (!e["center"] || !e["radius"]) r.fail(key, "a disc needs center and radius");
    o.shape = Obstacle::Shape::Disc;
    o.center = r.numbers(e["center"], key + ".center", 2);
    o.radius = r.number(e["radius"], key + ".radius");
    if (!(o.radius > 0.0)) r.fail(key + ".radius", "must be > 0");
  } else {
    r.fail(key + ".shape", fmt::format("'{}' is not a shape (rect or disc)", shape));
  }
  return o;
}

/// `loss: 30%` (whole percents, as --network-profile's) for `for: 20` seconds, on `robot`'s
/// link or, without one, the whole fleet's.
void readNetwork(const Reader& r, const YAML::Node& e, const std::string& key,
                 ScenarioEvent& event) {
  r.onlyKeys(e, key, {"at", "type", "robot", "loss", "for"});
  if (e["robot"]) event.robot = r.text(e["robot"], key + ".robot");
  if (!e["loss"]) r.fail(key + ".loss", "missing (a share of messages, e.g. 30%)");
  std::string loss = r.text(e["loss"], key + ".loss");
  const bool percent = !loss.empty() && loss.back() == '%';
  if (percent) loss.pop_back();
  std::size_t used = 0;
  int value = -1;
  try {
    value = std::stoi(loss, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (!percent || used != loss.size() || value < 0 || value > 100) {
    r.fail(key + ".loss", "must be whole percents from 0% to 100% (e.g. 30%)");
  }
  event.loss = value / 100.0;
  if (!e["for"]) r.fail(key + ".for", "missing (how long the burst lasts, seconds)");
  const double length = r.number(e["for"], key + ".for");
  if (!(length > 0.0) || !std::isfinite(length))
    r.fail(key + ".for", "must be a time > 0 (seconds)");
  event.length = std::chrono::nanoseconds(std::llround(length * 1e9));
}

ScenarioEvent readEvent(const Reader& r, const YAML::Node& e, const std::string& key) {
  r.requireMap(e, key);
  if (!e["at"]) r.fail(key + ".at", "missing");
  if (!e["type"]) r.fail(key + ".type", "missing");
  ScenarioEvent event;
  event.at_mark = markOf(e["at"]);
  event.type_mark = markOf(e["type"]);
  event.robot_mark = markOf(e["robot"]);
  event.id_mark = markOf(e["id"]);
  const double at = r.number(e["at"], key + ".at");
  if (!(at >= 0.0) || !std::isfinite(at)) r.fail(key + ".at", "must be a time >= 0 (seconds)");
  event.at = std::chrono::nanoseconds(std::llround(at * 1e9));
  const std::string type = r.text(e["type"], key + ".type");
  const auto* found = std::find_if(std::begin(kTypes), std::end(kTypes),
                                   [&](const TypeName& t) { return type == t.name; });
  if (found == std::end(kTypes)) {
    r.fail(key + ".type", fmt::format("unknown event type '{}' (obstacle_add, obstacle_remove, "
                                      "battery, power_off, power_on, network)",
                                      type));
  }
  event.type = found->type;
  const auto robot = [&] {
    if (!e["robot"]) r.fail(key + ".robot", "missing");
    return r.text(e["robot"], key + ".robot");
  };
  switch (event.type) {
    case ScenarioEvent::Type::ObstacleAdd:
      event.obstacle = readObstacle(r, e, key);
      break;
    case ScenarioEvent::Type::ObstacleRemove:
      r.onlyKeys(e, key, {"at", "type", "id"});
      if (!e["id"]) r.fail(key + ".id", "missing");
      event.obstacle.id = r.text(e["id"], key + ".id");
      break;
    case ScenarioEvent::Type::Battery:
      r.onlyKeys(e, key, {"at", "type", "robot", "level"});
      event.robot = robot();
      if (!e["level"]) r.fail(key + ".level", "missing");
      event.level = r.number(e["level"], key + ".level");
      if (!(event.level >= 0.0 && event.level <= 1.0)) {
        r.fail(key + ".level", "must be between 0 and 1");
      }
      break;
    case ScenarioEvent::Type::PowerOff:
    case ScenarioEvent::Type::PowerOn:
      r.onlyKeys(e, key, {"at", "type", "robot"});
      event.robot = robot();
      break;
    case ScenarioEvent::Type::Network:
      readNetwork(r, e, key, event);
      break;
  }
  return event;
}

Scenario readScenario(const Reader& r, std::string text) {
  const YAML::Node root = r.loadText(text);
  Scenario scenario;
  scenario.path = r.file();
  scenario.source = std::move(text);
  if (!root || root.IsNull()) return scenario;
  r.requireMap(root, "");
  r.onlyKeys(root, "", {"events"});
  const YAML::Node events = root["events"];
  if (!events || events.IsNull()) return scenario;
  if (!events.IsSequence()) r.fail("events", "must be a list");
  for (std::size_t i = 0; i < events.size(); ++i) {
    scenario.events.push_back(readEvent(r, events[i], fmt::format("events[{}]", i)));
  }
  std::stable_sort(scenario.events.begin(), scenario.events.end(),
                   [](const ScenarioEvent& a, const ScenarioEvent& b) { return a.at < b.at; });
  return scenario;
}

}  // namespace

const char* toString(ScenarioEvent::Type type) {
  for (const auto& t : kTypes) {
    if (t.type == type) return t.name;
  }
  return "?";
}

std::vector<Obstacle> Scenario::obstaclesAt(std::chrono::nanoseconds t) const {
  std::vector<Obstacle> present;
  for (const ScenarioEvent& e : events) {
    if (e.at > t) break;
    const auto same = [&](const Obstacle& o) { return o.id == e.obstacle.id; };
    if (e.type == ScenarioEvent::Type::ObstacleAdd) {
      std::erase_if(present, same);
      present.push_back(e.obstacle);
    } else if (e.type == ScenarioEvent::Type::ObstacleRemove) {
      std::erase_if(present, same);
    }
  }
  return present;
}

std::string Scenario::line(int line) const {
  std::size_t begin = 0;
  for (int i = 1; i < line; ++i) {
    begin = source.find('\n', begin);
    if (begin == std::string::npos) return {};
    ++begin;
  }
  if (line < 1 || begin >= source.size()) return {};
  std::size_t end = source.find('\n', begin);
  if (end == std::string::npos) end = source.size();
  if (end > begin && source[end - 1] == '\r') --end;
  return source.substr(begin, end - begin);
}

Scenario loadScenario(const std::string& path) {
  const Reader r(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) r.fail("", "cannot read the file");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) r.fail("", "cannot read the file");
  return readScenario(r, std::move(text));
}

Scenario parseScenario(const std::string& text, const std::string& name) {
  const Reader r(name);
  return readScenario(r, text);
}

}  // namespace canopy::sim
