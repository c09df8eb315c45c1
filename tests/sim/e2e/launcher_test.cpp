// The launcher's parts on their own: agent processes (with a shell standing in for an agent),
// laps and goal order from telemetry, the closest approach, the progress view and the report.

#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "canopy/sim_launcher/agent_process.h"
#include "canopy/sim_launcher/fleet_monitor.h"
#include "canopy/sim_launcher/progress_view.h"
#include "canopy/sim_launcher/run_report.h"

namespace canopy::sim_launcher {
namespace {

namespace fs = std::filesystem;

fs::path tempDir(const std::string& name) {
  fs::path dir =
      fs::temp_directory_path() / ("canopy-launcher-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

AgentCommand shell(const fs::path& dir, const std::string& script) {
  return {"/bin/sh", {"-c", script}, (dir / "out").string(), (dir / "err").string(), ""};
}

TEST(AgentProcess, WaitsForTheReadyLineAndStopsOnSigint) {
  const fs::path dir = tempDir("ready");
  AgentProcess p("r1", shell(dir,
                             "trap 'exit 0' INT; sleep 0.3; echo 'canopy-agent: ready "
                             "host=r1'; while true; do sleep 0.05; done"));
  p.start();
  EXPECT_FALSE(p.ready());
  ASSERT_TRUE(p.waitReady(std::chrono::seconds(20)));
  EXPECT_TRUE(p.running());
  p.signal(SIGINT);
  const auto exit = p.wait(std::chrono::seconds(20));
  ASSERT_TRUE(exit);
  EXPECT_EQ(exit->code, 0);
  EXPECT_EQ(exit->signal, 0);
}

TEST(AgentProcess, ReadyFailsWhenTheChildExitsFirstAndKeepsItsStderr) {
  const fs::path dir = tempDir("exits");
  AgentProcess p("r1", shell(dir, "echo 'bad bundle' >&2; exit 2"));
  p.start();
  EXPECT_FALSE(p.waitReady(std::chrono::seconds(20)));
  ASSERT_TRUE(p.lastExit());
  EXPECT_EQ(p.lastExit()->code, 2);
  EXPECT_NE(p.stderrTail().find("bad bundle"), std::string::npos);
}

TEST(AgentProcess, KillIsAPowerCutAndTheAgentCanStartAgain) {
  const fs::path dir = tempDir("kill");
  AgentProcess p("r2", shell(dir, "trap '' INT; echo 'canopy-agent: ready host=r2'; sleep 100"));
  p.start();
  ASSERT_TRUE(p.waitReady(std::chrono::seconds(20)));
  const ExitStatus killed = p.kill();
  EXPECT_EQ(killed.signal, SIGKILL);
  EXPECT_FALSE(p.running());
  p.start();
  EXPECT_TRUE(p.waitReady(std::chrono::seconds(20)));
  EXPECT_EQ(p.kill().signal, SIGKILL);
}

TEST(AgentProcess, ItsOwnProcessGroupReceivesTheSignal) {
  const fs::path dir = tempDir("group");
  // The child starts a grandchild; SIGKILL to the group ends both.
  AgentProcess p("r3", shell(dir, "sleep 100 & echo $! > " + (dir / "grandchild").string() +
                                      "; echo 'canopy-agent: ready host=r3'; wait"));
  p.start();
  ASSERT_TRUE(p.waitReady(std::chrono::seconds(20)));
  pid_t grandchild = 0;
  std::ifstream(dir / "grandchild") >> grandchild;
  ASSERT_GT(grandchild, 0);
  EXPECT_EQ(::getpgid(grandchild), p.pid());
  p.kill();
  // Gone, or a zombie waiting for whoever inherited it to reap it.
  auto alive = [&] {
    std::ifstream stat("/proc/" + std::to_string(grandchild) + "/stat");
    std::string pid, name, state;
    return stat >> pid >> name >> state && state != "Z";
  };
  for (int i = 0; i < 500 && alive(); ++i) ::usleep(10'000);
  EXPECT_FALSE(alive());
}

TelemetrySample sample(const std::string& robot, double t, double x, double y, std::uint32_t seq,
                       std::string event = {}, double distance = 0) {
  TelemetrySample s;
  s.robot = robot;
  s.sim_time_ns = static_cast<std::int64_t>(t * 1e9);
  s.x = x, s.y = y;
  s.event_seq = seq;
  s.last_event = std::move(event);
  s.distance = distance;
  s.nav_state = "following";
  s.battery = 0.8;
  return s;
}

const std::vector<format::Pose2D> kSquare = {{0, 0, 0}, {4, 0, 0}, {4, 4, 0}, {0, 4, 0}};

TEST(FleetMonitor, ALapIsReachingEveryGoalOnceAndTheOrderIsKept) {
  FleetMonitor m({"r1", "r2"}, kSquare);
  m.add(sample("r1", 0.0, 0, 0, 0));
  m.add(sample("r2", 0.0, 4, 4, 0));
  const char* reached[] = {"goal_reached (0.00, 0.00)", "goal_reached (4.00, 0.00)",
                           "goal_reached (4.00, 4.00)", "goal_reached (0.00, 4.00)",
                           "goal_reached (0.00, 0.00)"};
  for (std::uint32_t i = 0; i < 5; ++i) m.add(sample("r1", 1.0 + i, 0, 0, i + 1, reached[i], i));
  m.add(sample("r1", 7.0, 0, 0, 6, "costmap_cleared global", 5));
  const std::vector<RobotRecord> s = m.snapshot();
  EXPECT_EQ(s[0].laps, 1);
  ASSERT_EQ(s[0].visits.size(), 5u);
  EXPECT_EQ(s[0].visits[3].goal, 3);
  EXPECT_TRUE(visitsInOrder(s[0].visits, 4));
  EXPECT_EQ(m.minLaps(), 0);  // r2 has done none
  EXPECT_EQ(m.events().size(), 6u);
}

TEST(FleetMonitor, ASampleThatArrivesLateIsNeitherASecondVisitNorANewLife) {
  FleetMonitor m({"r1"}, kSquare);
  m.add(sample("r1", 0.5, 0, 0, 0, {}, 0.5));
  m.add(sample("r1", 1.0, 0, 0, 1, "goal_reached (0.00, 0.00)", 1.0));
  m.add(sample("r1", 1.0, 0, 0, 2, "planned (4.00, 0.00)", 1.0));
  // The first of those two again, and one from before them with a shorter odometer.
  m.add(sample("r1", 1.0, 0, 0, 1, "goal_reached (0.00, 0.00)", 1.0));
  m.add(sample("r1", 0.9, 0, 0, 0, {}, 0.8));
  m.add(sample("r1", 2.0, 1, 0, 2, "planned (4.00, 0.00)", 2.0));
  const RobotRecord r = m.snapshot()[0];
  EXPECT_EQ(r.visits.size(), 1u);
  EXPECT_EQ(r.lives, 1);
  EXPECT_EQ(m.events().size(), 2u);
  EXPECT_DOUBLE_EQ(r.distance, 2.0);
}

TEST(FleetMonitor, ARestartedAgentIsANewLifeAndItsDistanceAddsUp) {
  FleetMonitor m({"r2"}, kSquare);
  m.add(sample("r2", 1.0, 0, 0, 0, {}, 0.0));
  m.add(sample("r2", 5.0, 2, 0, 3, "goal_reached (4.00, 0.00)", 2.0));
  m.setPowered("r2", false, 6.0);
  EXPECT_FALSE(m.snapshot()[0].powered);
  m.setPowered("r2", true, 9.0);
  m.add(sample("r2", 9.5, 4, 0, 0, {}, 0.0));
  m.add(sample("r2", 10.0, 4, 1, 1, "goal_reached (4.00, 4.00)", 1.0));
  const RobotRecord r = m.snapshot()[0];
  EXPECT_EQ(r.lives, 2);
  EXPECT_DOUBLE_EQ(r.distance, 3.0);
  EXPECT_EQ(r.trajectory.back().life, 2);
  ASSERT_EQ(r.visits.size(), 2u);
  EXPECT_TRUE(visitsInOrder(r.visits, 4));
}

// A new life that the launcher meets a discovery late, after it has planned and reached a
// goal: the sample it first hears carries the robot's last events (RobotState::recent_events),
// and the visit counts, at the time it happened. So does an event in a sample that was lost.
TEST(FleetMonitor, EventsASampleCarriesAreSeenWhenItsEarlierSamplesWereNot) {
  FleetMonitor m({"r3"}, kSquare);
  m.add(sample("r3", 1.0, 4, 4, 1, "goal_reached (4.00, 4.00)", 5.0));
  m.setPowered("r3", false, 2.0);
  m.setPowered("r3", true, 5.0);
  TelemetrySample first = sample("r3", 9.0, 0, 4, 3, "planned (0.00, 0.00)", 3.0);
  first.recent_events = {{5'100'000'000, "planned (0.00, 4.00)"},
                         {8'700'000'000, "goal_reached (0.00, 4.00)"},
                         {9'000'000'000, "planned (0.00, 0.00)"}};
  m.add(first);
  // Event 4 was in a sample that never arrived; 5 comes with it.
  TelemetrySample later = sample("r3", 14.0, 0, 0, 5, "planned (4.00, 0.00)", 7.0);
  later.recent_events = {{9'000'000'000, "planned (0.00, 0.00)"},
                         {13'900'000'000, "goal_reached (0.00, 0.00)"},
                         {14'000'000'000, "planned (4.00, 0.00)"}};
  m.add(later);
  const RobotRecord r = m.snapshot()[0];
  EXPECT_EQ(r.lives, 2);
  ASSERT_EQ(r.visits.size(), 3u);
  EXPECT_EQ(r.visits[1].goal, 3);
  EXPECT_DOUBLE_EQ(r.visits[1].t, 8.7);
  EXPECT_EQ(r.visits[2].goal, 0);
  EXPECT_DOUBLE_EQ(r.visits[2].t, 13.9);
  EXPECT_TRUE(visitsInOrder(r.visits, 4));
  // Each event once: 1 before the cut, the cut's two, 3 of the new life's first sample, 2 after.
  EXPECT_EQ(m.events().size(), 8u);
}

TEST(RunReport, GoalsOutOfOrderAreNotInOrder) {
  std::vector<GoalVisit> v = {{0, 1}, {1, 2}, {2, 0}};
  EXPECT_FALSE(visitsInOrder(v, 4));
  v = {{0, 3}, {1, 0}, {2, 1}};
  EXPECT_TRUE(visitsInOrder(v, 4));
  v = {{0, -1}};
  EXPECT_FALSE(visitsInOrder(v, 4));
}

TEST(RunReport, ClosestApproachInterpolatesAndSkipsARobotThatIsOff) {
  RobotRecord a, b;
  a.name = "a", b.name = "b";
  a.trajectory = {{0, 0, 0, 1}, {10, 10, 0, 1}};
  b.trajectory = {{0, 10, 1, 1}, {10, 0, 1, 1}};
  const std::vector<ReportRobot> robots = {{"a", 0.2, {}}, {"b", 0.3, {}}};
  std::vector<Approach> found = closestApproaches(robots, {a, b});
  ASSERT_EQ(found.size(), 1u);
  // Only sampled times are compared: at t = 0 and t = 10 they are hypot(10, 1) apart.
  EXPECT_LE(found[0].distance, std::hypot(10.0, 1.0));
  EXPECT_DOUBLE_EQ(found[0].min_allowed, 0.5);
  a.trajectory = {{0, 0, 0, 1}, {4, 4, 0, 1}, {5, 5, 0, 1}, {6, 6, 0, 2}, {10, 10, 0, 2}};
  b.trajectory = {{5.5, 5.5, 0.1, 1}};
  found = closestApproaches(robots, {a, b});
  // At t = 5.5 a is between two lives (off): no pair of positions exists.
  EXPECT_TRUE(found.empty());
}

RunReportInput smallRun() {
  RunReportInput in;
  in.program = "p.task";
  in.goals = kSquare;
  in.map.width = 4, in.map.height = 2, in.map.resolution = 1.0;
  in.map.blocked = {true, false, false, true, false, false, false, false};
  in.robots = {{"r1", 0.2, {0, 0, 0}}};
  RobotRecord r;
  r.name = "r1";
  r.trajectory = {{0, 0, 0, 1}, {1, 1, 0, 1}};
  r.visits = {{1, 1, 4, 0}};
  r.laps = 0;
  in.records = {r};
  in.recoveries = {{"r1",
                    "task recovery",
                    "Fallback/x",
                    1,
                    2,
                    "ComputePathToPose FAILURE",
                    {"ClearCostmap(map=global)"},
                    "SUCCESS",
                    true,
                    "FAILURE",
                    {1.5}}};
  in.events = {{1, "r1", "goal_reached (4.00, 0.00)"}};
  return in;
}

TEST(RunReport, TheSummaryHasTheRobotsGoalsAndRecoveries) {
  const nlohmann::json j = nlohmann::json::parse(summaryJson(smallRun()));
  EXPECT_EQ(j["robots"]["r1"]["goals_reached"], nlohmann::json::array({1}));
  EXPECT_EQ(j["recoveries"][0]["trigger"], "ComputePathToPose FAILURE");
  EXPECT_EQ(j["recoveries"][0]["actions"][0], "ClearCostmap(map=global)");
  EXPECT_TRUE(j["recoveries"][0]["retried"].get<bool>());
  const std::string text = summaryText(smallRun());
  EXPECT_NE(text.find("task recovery after ComputePathToPose FAILURE"), std::string::npos);
}

// A Nav2-style recovery, `reactive fallback { GoalUpdated(goal = goal); round_robin { ...
// Wait(5s); BackUp(); } }`, re-runs its condition every tick: the summary names each action
// once, with its count and the time it repeated over; summary.json keeps every start.
TEST(RunReport, ARecoveryIsSummarisedByWhatItDidNotTickByTick) {
  RunReportInput in = smallRun();
  RecoveryRun& run = in.recoveries[0];
  run.kind = "recovery tree";
  run.actions = {"GoalUpdated", "Wait(5s)"};
  run.action_times = {10.0, 10.0};
  for (int k = 1; k < 100; ++k) {
    run.actions.push_back("GoalUpdated");
    run.action_times.push_back(10.0 + k * (5.0 / 99));  // every tick for 5 s
  }
  run.actions.push_back("BackUp()");
  run.action_times.push_back(15.0);
  const std::string text = summaryText(in);
  EXPECT_NE(text.find("GoalUpdated \u00d7100 (5.0 s), Wait(5s), BackUp() -> SUCCESS"),
            std::string::npos)
      << text;
  EXPECT_EQ(text.find("GoalUpdated, GoalUpdated"), std::string::npos);
  const std::vector<ActionSummary> summary = summarizeActions(run);
  ASSERT_EQ(summary.size(), 3u);
  EXPECT_EQ(summary[0].count, 100);
  EXPECT_DOUBLE_EQ(summary[0].first, 10.0);
  EXPECT_NEAR(summary[0].last, 15.0, 1e-9);
  const nlohmann::json j = nlohmann::json::parse(summaryJson(in));
  ASSERT_EQ(j["recoveries"][0]["actions"].size(), 102u);
  EXPECT_EQ(j["recoveries"][0]["actions"][1], "Wait(5s)");
  EXPECT_EQ(j["recoveries"][0]["actions"][101], "BackUp()");
  ASSERT_EQ(j["recoveries"][0]["action_times"].size(), 102u);
  EXPECT_DOUBLE_EQ(j["recoveries"][0]["action_times"][2].get<double>(), 10.051);
  // Without start times (an older caller), counts only.
  run.action_times.clear();
  EXPECT_EQ(actionSummaryText(run), "GoalUpdated \u00d7100, Wait(5s), BackUp()");
}

TEST(RunReport, AgentsKilledAfterSigintAreNamed) {
  RunReportInput in = smallRun();
  in.discovery = "127.0.0.1:40000";
  in.processes = {{"r1", "killed by Killed", {}, 1.0, 1000, true},
                  {"tpu", "exit status 0", {}, 0.5, 1000, false}};
  const nlohmann::json j = nlohmann::json::parse(summaryJson(in));
  EXPECT_TRUE(j["processes"][0]["killed_at_stop"].get<bool>());
  EXPECT_FALSE(j["processes"][1]["killed_at_stop"].get<bool>());
  EXPECT_EQ(j["discovery"], "127.0.0.1:40000");
  const std::string text = summaryText(in);
  EXPECT_NE(text.find("1 did not stop on SIGINT in time and were killed: r1"), std::string::npos)
      << text;
  EXPECT_NE(text.find("discovery: 127.0.0.1:40000"), std::string::npos);
}

TEST(AgentProcess, AnotherReadyTextMarksAProcessThatIsNotAnAgent) {
  const fs::path dir = tempDir("ready-text");
  AgentCommand c = shell(dir, "echo 'Server is running'; while true; do sleep 0.05; done");
  c.ready_text = "Server is running";
  AgentProcess p("discovery-server", c);
  p.start();
  EXPECT_TRUE(p.waitReady(std::chrono::seconds(20)));
  p.kill();
}

TEST(RunReport, TheSvgDrawsTheMapRunsGoalsAndOnePathPerLife) {
  RunReportInput in = smallRun();
  in.records[0].trajectory.push_back({3, 2, 2, 2});
  const std::string svg = trajectorySvg(in);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  // Two blocked runs of one cell each in the bottom row, four goals, two lives.
  auto count = [&](const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = svg.find(what); at != std::string::npos; at = svg.find(what, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("<polyline"), 2u);
  EXPECT_EQ(count(">G"), 4u);
  EXPECT_EQ(count("width=\"60.0\" height=\"60.0\""), 2u);
}

TEST(ProgressView, PlainOutputPrintsARobotOnlyWhenItChanged) {
  std::ostringstream out;
  ProgressView view(out, false, 2);
  RobotRecord r;
  r.name = "r1";
  r.seen = true;
  r.last.nav_state = "following";
  r.last.battery = 0.5;
  view.update({r}, 1.0);
  view.update({r}, 2.0);
  r.last.battery = 0.4;  // not a change worth a line
  view.update({r}, 3.0);
  r.laps = 1;
  view.update({r}, 4.0);
  const std::string text = out.str();
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 2);
  EXPECT_NE(text.find("laps 1/2"), std::string::npos);
  EXPECT_EQ(text.find('\x1b'), std::string::npos);
}

TEST(ProgressView, ATerminalIsRedrawnInPlace) {
  std::ostringstream out;
  ProgressView view(out, true, 1);
  RobotRecord r;
  r.name = "r1";
  view.update({r}, 1.0);
  view.update({r}, 2.0);
  EXPECT_NE(out.str().find("\x1b[2F"), std::string::npos);  // up over the two lines drawn
}

}  // namespace
}  // namespace canopy::sim_launcher
