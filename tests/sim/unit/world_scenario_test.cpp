#include <gtest/gtest.h>

#include "canopy/sim/world.h"
#include "sim_test_support.h"

namespace canopy::sim {
namespace {

using namespace std::chrono_literals;
using test::ScratchDir;
using test::sourcePath;

template <class Error, class F>
void expectError(F&& f, std::initializer_list<std::string> parts) {
  try {
    f();
    FAIL() << "no error";
  } catch (const Error& e) {
    for (const auto& part : parts) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos)
          << "'" << e.what() << "' lacks '" << part << "'";
    }
  }
}

TEST(Scenario, ParsesSortsAndTellsWhichObstaclesArePresent) {
  const Scenario s = parseScenario(R"(
events:
  - { at: 45, type: obstacle_remove, id: box }
  - { at: 20.5, type: obstacle_add, id: box, shape: rect, min: [8.7, 0.7], max: [9.3, 1.3] }
  - { at: 30, type: battery, robot: r1, level: 0.1 }
  - { at: 30, type: obstacle_add, id: pole, shape: disc, center: [2, 3], radius: 0.2 }
  - { at: 60, type: power_off, robot: r2 }
  - { at: 90, type: power_on, robot: r2 }
)",
                                   "s.yaml");
  ASSERT_EQ(s.events.size(), 6u);
  EXPECT_EQ(s.events[0].type, ScenarioEvent::Type::ObstacleAdd);
  EXPECT_EQ(s.events[0].at, 20500ms);
  EXPECT_EQ(s.events[1].type, ScenarioEvent::Type::Battery);  // stable for equal times
  EXPECT_EQ(s.events[1].robot, "r1");
  EXPECT_DOUBLE_EQ(s.events[1].level, 0.1);
  EXPECT_EQ(s.events[2].obstacle.shape, Obstacle::Shape::Disc);
  EXPECT_EQ(s.events[3].type, ScenarioEvent::Type::ObstacleRemove);
  EXPECT_EQ(s.events[4].type, ScenarioEvent::Type::PowerOff);
  EXPECT_STREQ(toString(s.events[5].type), "power_on");
  EXPECT_TRUE(s.obstaclesAt(20s).empty());
  EXPECT_EQ(s.obstaclesAt(21s).size(), 1u);
  EXPECT_EQ(s.obstaclesAt(40s).size(), 2u);
  ASSERT_EQ(s.obstaclesAt(50s).size(), 1u);
  EXPECT_EQ(s.obstaclesAt(50s)[0].id, "pole");
  EXPECT_TRUE(parseScenario("", "empty.yaml").events.empty());
}

TEST(Scenario, EveryBadEventIsAClearError) {
  const auto bad = [](const std::string& text, std::initializer_list<std::string> parts) {
    expectError<ScenarioError>([&] { parseScenario(text, "bad.yaml"); }, parts);
  };
  bad("events: [ { type: power_off, robot: r1 } ]", {"bad.yaml", "events[0].at", "missing"});
  bad("events: [ { at: -1, type: power_off, robot: r1 } ]", {"events[0].at", ">= 0"});
  bad("events: [ { at: soon, type: power_off, robot: r1 } ]", {"events[0].at", "number"});
  bad("events: [ { at: 1, type: explode } ]", {"events[0].type", "'explode'"});
  bad("events: [ { at: 1, type: power_on } ]", {"events[0].robot", "missing"});
  bad("events: [ { at: 1, type: battery, robot: r1, level: 2 } ]", {"level", "between 0 and 1"});
  bad("events: [ { at: 1, type: obstacle_add, id: a, shape: star } ]", {"shape", "'star'"});
  bad("events: [ { at: 1, type: obstacle_add, id: a, shape: rect, min: [1, 1], max: [0, 2] } ]",
      {"events[0].max", "above min"});
  bad("events: [ { at: 1, type: obstacle_add, id: a, shape: disc, center: [1, 1] } ]",
      {"center and radius"});
  bad("events: [ { at: 1, type: power_off, robot: r1, when: now } ]",
      {"events[0].when", "unknown key"});
  bad("evnts: []", {"evnts", "unknown key"});
  bad("events: 3", {"events", "list"});
  bad("events: [ [1, 2] ]", {"events[0]", "mapping"});
  bad("events: [ {", {"bad.yaml", "invalid YAML"});
  expectError<ScenarioError>([] { loadScenario("/nonexistent/s.yaml"); }, {"cannot read"});
}

TEST(World, LoadsTheLabWorld) {
  const WorldConfig w = loadWorld(sourcePath("examples/maps/lab.world.yaml"));
  EXPECT_EQ(w.robots.size(), 3u);
  const RobotConfig& r2 = w.robot("r2");
  EXPECT_DOUBLE_EQ(r2.start.x, 9.0);
  EXPECT_DOUBLE_EQ(r2.dock.x, 9.5);
  EXPECT_DOUBLE_EQ(r2.radius, 0.2);
  EXPECT_DOUBLE_EQ(r2.limits.max_speed, 0.5);
  EXPECT_EQ(w.map.width(), 200);
  EXPECT_TRUE(w.scenario.events.empty());
  expectError<WorldError>([&] { w.robot("r9"); }, {"no robot 'r9'"});
  const WorldConfig with = loadWorld(sourcePath("examples/maps/lab.world.yaml"),
                                     sourcePath("examples/maps/lab_blocked_goal.scenario.yaml"));
  EXPECT_EQ(with.scenario.events.size(), 5u);
}

TEST(World, EveryBadWorldIsAClearError) {
  ScratchDir dir;
  const std::string map = sourcePath("examples/maps/lab.yaml");
  const auto world = [&](const std::string& body) {
    return dir.write("w.yaml", "map: " + map + "\n" + body);
  };
  const auto bad = [&](const std::string& body, std::initializer_list<std::string> parts) {
    const std::string path = world(body);
    expectError<WorldError>([&] { loadWorld(path); }, parts);
  };
  bad("robots: { r1: { start: [1, 1, 0] } }\nspeed: 3\n", {"w.yaml", "speed", "unknown key"});
  bad("robots: {}\n", {"robots", "robot names"});
  bad("robots: { r1: { dock: [1, 1, 0] } }\n", {"robots.r1.start", "missing"});
  bad("robots: { r1: { start: [1, 1] } }\n", {"robots.r1.start", "3 numbers"});
  bad("robots: { r1: { start: [5, 3, 0] } }\n", {"robots.r1.start", "obstacle"});
  bad("robots: { r1: { start: [1, 1, 0], dock: [0.05, 1, 0] } }\n", {"robots.r1.dock"});
  bad("robots: { r1: { start: [1, 1, 0], max_speed: 0 } }\n", {"robots.r1.max_speed", "> 0"});
  bad("robots: { r1: { start: [1, 1, 0], battery: { level: 3 } } }\n",
      {"robots.r1.battery.level", "between 0 and 1"});
  bad("robots: { r1: { start: [1, 1, 0], battery: { levle: 1 } } }\n",
      {"robots.r1.battery.levle", "unknown key"});
  bad("defaults: { start: [1, 1, 0] }\nrobots: { r1: { start: [1, 1, 0] } }\n",
      {"defaults.start", "unknown key"});
  bad("step: 0.5\nrobots: { r1: { start: [1, 1, 0] } }\n", {"step", "at most"});
  bad("seed: 1.5\nrobots: { r1: { start: [1, 1, 0] } }\n", {"seed", "integer"});
  const std::string no_map = dir.write("nomap.yaml", "robots: { r1: { start: [1, 1, 0] } }\n");
  expectError<WorldError>([&] { loadWorld(no_map); }, {"nomap.yaml", "map", "missing"});
  const std::string gone =
      dir.write("gone.yaml", "map: missing_map.yaml\nrobots: { r1: { start: [1, 1, 0] } }\n");
  expectError<WorldError>([&] { loadWorld(gone); }, {"gone.yaml: map:", "cannot read"});
  const std::string bad_scenario = dir.write(
      "bs.yaml", "map: " + map + "\nscenario: s.yaml\nrobots: { r1: { start: [1, 1, 0] } }\n");
  dir.write("s.yaml", "events: [ { at: 1, type: nope } ]\n");
  expectError<WorldError>([&] { loadWorld(bad_scenario); }, {"bs.yaml: scenario:", "'nope'"});
}

TEST(World, DefaultsApplyAndRobotsOverride) {
  ScratchDir dir;
  const std::string path = dir.write(
      "w.yaml",
      "map: " + sourcePath("examples/maps/lab.yaml") +
          "\ndefaults: { radius: 0.3, max_speed: 0.8 }\n"
          "robots:\n  a: { start: [1, 1, 0] }\n  b: { start: [9, 1, 0], max_speed: 0.4 }\n");
  const WorldConfig w = loadWorld(path);
  EXPECT_DOUBLE_EQ(w.robot("a").radius, 0.3);
  EXPECT_DOUBLE_EQ(w.robot("a").limits.max_speed, 0.8);
  EXPECT_DOUBLE_EQ(w.robot("b").limits.max_speed, 0.4);
  EXPECT_DOUBLE_EQ(w.robot("a").dock.x, 1.0);  // the dock defaults to the start
}

}  // namespace
}  // namespace canopy::sim
