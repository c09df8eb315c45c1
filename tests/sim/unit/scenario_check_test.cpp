// A scenario checked against its world (scenario_check.h): every problem with its position,
// snippet and note, in the compiler's layout, and all of them at once.

#include "canopy/sim/scenario_check.h"

#include <gtest/gtest.h>

#include "sim_test_support.h"

namespace canopy::sim {
namespace {

using namespace std::chrono_literals;
using test::ScratchDir;
using test::sourcePath;

/// The lab world: robots r1, r2, r3.
const WorldConfig& lab() {
  static const WorldConfig kWorld = loadWorld(sourcePath("examples/maps/lab.world.yaml"));
  return kWorld;
}

std::string check(const std::string& text, std::chrono::nanoseconds run_end = kNoRunEnd) {
  return renderDiagnostics(checkScenario(lab(), parseScenario(text, "s.yaml"), run_end));
}

TEST(ScenarioCheck, AGoodScenarioHasNothingToSay) {
  const WorldConfig& w = lab();
  const Scenario s = loadScenario(sourcePath("examples/maps/lab_blocked_goal.scenario.yaml"));
  EXPECT_TRUE(checkScenario(w, s).empty());
  EXPECT_TRUE(checkScenario(w, s, 90s).empty());  // the last event is at 90 s: not after it
}

TEST(ScenarioCheck, AnUnknownRobotIsAnErrorWithItsPositionAndTheNearestName) {
  EXPECT_EQ(check("events:\n"
                  "  - { at: 60, type: power_off, robot: r9 }\n"),
            "s.yaml:2:39: error[S0001]: unknown robot `r9`\n"
            " 2 |   - { at: 60, type: power_off, robot: r9 }\n"
            "   |                                       ^~\n"
            "note: did you mean `r1`?\n"
            "1 error generated.\n");
  EXPECT_EQ(check("events:\n"
                  "  - at: 3\n"
                  "    type: battery\n"
                  "    robot: \"forklift\"\n"
                  "    level: 0.5\n"),
            "s.yaml:4:12: error[S0001]: unknown robot `forklift`\n"
            " 4 |     robot: \"forklift\"\n"
            "   |            ^~~~~~~~~~\n"
            "note: the robots of " +
                sourcePath("examples/maps/lab.world.yaml") +
                " are r1, r2, r3\n"
                "1 error generated.\n");
}

TEST(ScenarioCheck, AnUnknownObstacleIsAnErrorWithTheNearestId) {
  EXPECT_EQ(check("events:\n"
                  "  - { at: 1, type: obstacle_add, id: box1, shape: disc, center: [2, 3], "
                  "radius: 0.2 }\n"
                  "  - { at: 5, type: obstacle_remove, id: bx1 }\n"
                  "  - { at: 6, type: obstacle_remove, id: crate }\n"),
            "s.yaml:3:41: error[S0002]: unknown obstacle `bx1`\n"
            " 3 |   - { at: 5, type: obstacle_remove, id: bx1 }\n"
            "   |                                         ^~~\n"
            "note: did you mean `box1`?\n"
            "s.yaml:4:41: error[S0002]: unknown obstacle `crate`\n"
            " 4 |   - { at: 6, type: obstacle_remove, id: crate }\n"
            "   |                                         ^~~~~\n"
            "note: no obstacle_add has the id `crate`\n"
            "2 errors generated.\n");
}

TEST(ScenarioCheck, AnObstacleRemovedBeforeItIsAddedOrTwice) {
  EXPECT_EQ(check("events:\n"
                  "  - { at: 40, type: obstacle_remove, id: box }\n"
                  "  - { at: 45, type: obstacle_add, id: box, shape: rect, min: [1, 1], "
                  "max: [2, 2] }\n"),
            "s.yaml:2:42: error[S0003]: obstacle `box` is removed at 40 s, before it is added\n"
            " 2 |   - { at: 40, type: obstacle_remove, id: box }\n"
            "   |                                          ^~~\n"
            "s.yaml:3:39: note: added here, at 45 s\n"
            " 3 |   - { at: 45, type: obstacle_add, id: box, shape: rect, min: [1, 1], max: [2, 2] "
            "}\n"
            "   |                                       ^~~\n"
            "1 error generated.\n");
  EXPECT_EQ(check("events:\n"
                  "  - { at: 1, type: obstacle_add, id: box, shape: rect, min: [1, 1], "
                  "max: [2, 2] }\n"
                  "  - { at: 2, type: obstacle_remove, id: box }\n"
                  "  - { at: 3.5, type: obstacle_remove, id: box }\n"),
            "s.yaml:4:43: error[S0003]: obstacle `box` is removed at 3.5 s, but it is no longer "
            "present\n"
            " 4 |   - { at: 3.5, type: obstacle_remove, id: box }\n"
            "   |                                           ^~~\n"
            "s.yaml:3:41: note: removed here, at 2 s\n"
            " 3 |   - { at: 2, type: obstacle_remove, id: box }\n"
            "   |                                         ^~~\n"
            "1 error generated.\n");
}

TEST(ScenarioCheck, PowerOnOfARobotThatIsOnAndPowerOffOfOneThatIsOff) {
  EXPECT_EQ(check("events:\n"
                  "  - { at: 10, type: power_on, robot: r2 }\n"),
            "s.yaml:2:21: error[S0004]: power_on of robot `r2` at 10 s, which is not off\n"
            " 2 |   - { at: 10, type: power_on, robot: r2 }\n"
            "   |                     ^~~~~~~~\n"
            "note: a robot is on from the start; no power_off of `r2` comes before this\n"
            "1 error generated.\n");
  // Events happen in the order of their times, not of their lines.
  EXPECT_EQ(check("events:\n"
                  "  - { at: 90, type: power_on, robot: r2 }\n"
                  "  - { at: 50, type: power_on, robot: r2 }\n"
                  "  - { at: 70, type: power_off, robot: r2 }\n"
                  "  - { at: 80, type: power_off, robot: r2 }\n"),
            "s.yaml:3:21: error[S0004]: power_on of robot `r2` at 50 s, which is not off\n"
            " 3 |   - { at: 50, type: power_on, robot: r2 }\n"
            "   |                     ^~~~~~~~\n"
            "s.yaml:4:21: note: its power_off comes later, at 70 s\n"
            " 4 |   - { at: 70, type: power_off, robot: r2 }\n"
            "   |                     ^~~~~~~~~\n"
            "s.yaml:5:21: error[S0005]: power_off of robot `r2` at 80 s, which is already off\n"
            " 5 |   - { at: 80, type: power_off, robot: r2 }\n"
            "   |                     ^~~~~~~~~\n"
            "s.yaml:4:21: note: powered off here, at 70 s\n"
            " 4 |   - { at: 70, type: power_off, robot: r2 }\n"
            "   |                     ^~~~~~~~~\n"
            "2 errors generated.\n");
  EXPECT_EQ(check("events:\n"
                  "  - { at: 1, type: power_off, robot: r3 }\n"
                  "  - { at: 2, type: power_on, robot: r3 }\n"
                  "  - { at: 3, type: power_on, robot: r3 }\n"),
            "s.yaml:4:20: error[S0004]: power_on of robot `r3` at 3 s, which is not off\n"
            " 4 |   - { at: 3, type: power_on, robot: r3 }\n"
            "   |                    ^~~~~~~~\n"
            "s.yaml:3:20: note: powered on here, at 2 s\n"
            " 3 |   - { at: 2, type: power_on, robot: r3 }\n"
            "   |                    ^~~~~~~~\n"
            "1 error generated.\n");
}

TEST(ScenarioCheck, AnEventAfterTheRunsEndIsAWarning) {
  const std::string text =
      "events:\n"
      "  - { at: 5, type: battery, robot: r1, level: 0.5 }\n"
      "  - { at: 120, type: power_off, robot: r1 }\n";
  EXPECT_EQ(check(text), "");
  const std::vector<Diagnostic> d = checkScenario(lab(), parseScenario(text, "s.yaml"), 90s);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].severity, Severity::Warning);
  EXPECT_EQ(errorCount(d), 0u);
  EXPECT_EQ(renderDiagnostics(d),
            "s.yaml:3:11: warning[S0006]: this power_off at 120 s comes after the run's end "
            "(90 s); it never happens\n"
            " 3 |   - { at: 120, type: power_off, robot: r1 }\n"
            "   |           ^~~\n"
            "1 warning generated.\n");
}

TEST(ScenarioCheck, EveryProblemIsReportedInOrderOfPosition) {
  const std::vector<Diagnostic> d = checkScenario(lab(),
                                                  parseScenario("events:\n"
                                                                "  - { at: 9, type: power_on, "
                                                                "robot: r1 }\n"
                                                                "  - { at: 1, type: battery, "
                                                                "robot: r4, level: 0.5 }\n"
                                                                "  - { at: 99, type: "
                                                                "obstacle_remove, id: x }\n",
                                                                "s.yaml"),
                                                  50s);
  ASSERT_EQ(d.size(), 4u);
  EXPECT_EQ(d[0].code, "S0004");
  EXPECT_EQ(d[0].mark.line, 2);
  EXPECT_EQ(d[1].code, "S0001");
  EXPECT_EQ(d[1].mark.line, 3);
  EXPECT_EQ(d[2].code, "S0006");  // line 4, the `at` of the late removal
  EXPECT_EQ(d[2].mark.column, 11);
  EXPECT_EQ(d[3].code, "S0002");  // line 4, its id
  EXPECT_EQ(errorCount(d), 3u);
}

TEST(ScenarioCheck, LoadingTheWorldRaisesEveryErrorOfItsScenario) {
  ScratchDir dir;
  const std::string scenario = dir.write("s.yaml",
                                         "events:\n"
                                         "  - { at: 60, type: power_off, robot: r9 }\n"
                                         "  - { at: 61, type: obstacle_remove, id: box }\n");
  try {
    loadWorld(sourcePath("examples/maps/lab.world.yaml"), scenario);
    FAIL() << "no error";
  } catch (const DiagnosticError& e) {
    ASSERT_EQ(e.diagnostics().size(), 2u);
    EXPECT_EQ(e.diagnostics()[0].code, "S0001");
    EXPECT_EQ(e.diagnostics()[0].file, scenario);
    EXPECT_EQ(e.diagnostics()[1].code, "S0002");
    EXPECT_EQ(std::string(e.what()), renderDiagnostics(e.diagnostics()));
  }
  // Late events need the run's end, which loading does not know: no error.
  const std::string late = dir.write("late.yaml",
                                     "events: [ { at: 1e6, type: power_off, "
                                     "robot: r1 } ]\n");
  EXPECT_EQ(loadWorld(sourcePath("examples/maps/lab.world.yaml"), late).scenario.events.size(), 1u);
}

}  // namespace
}  // namespace canopy::sim
