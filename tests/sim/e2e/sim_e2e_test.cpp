// The paper's experiment end to end: `canopy sim` on examples/patrol with three robot agents and
// the planner over DDS, faster than real time, asserted from the run report (summary.json) and
// the transition logs. Each test has its own DDS domain (180-199, and 225-229 for robots that share
// a process).

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <thread>

#include "canopy/engine/transition_log.h"
#include "canopy/format/bundle.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kPatrol = fs::path(CANOPY_SOURCE_DIR) / "examples/patrol";
// Wall-clock seconds of liveliness lease of the agents (their default) and the speed the tests
// run at; a lost robot is detected within the lease, i.e. within lease × speed simulated seconds.
constexpr double kLease = 2.0;
constexpr double kSpeed = 5.0;

struct SimRun {
  int status = -1;
  fs::path report;
  json summary;
  std::string output;
};

/// Runs `canopy sim PROGRAM --report DIR ARGS...`, interrupting it (SIGINT, as Ctrl-C) once
/// `interrupt_when(report)` holds, or after `timeout`.
SimRun runSim(const std::string& name, std::vector<std::string> args,
              std::chrono::seconds timeout = std::chrono::seconds(150),
              const std::function<bool(const fs::path&)>& interrupt_when = {}) {
  SimRun run;
  run.report =
      fs::temp_directory_path() / ("canopy-sim-e2e-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(run.report);
  std::vector<std::string> argv = {CANOPY_BIN,
                                   "sim",
                                   (kPatrol / "patrol.task").string(),
                                   "--report",
                                   run.report.string(),
                                   "--speed",
                                   std::to_string(kSpeed)};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> c_argv;
  for (std::string& a : argv) c_argv.push_back(a.data());
  c_argv.push_back(nullptr);
  const fs::path out = fs::temp_directory_path() / ("canopy-sim-e2e-" + name + ".out");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = -1;
  const int error = posix_spawn(&pid, CANOPY_BIN, &actions, nullptr, c_argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (error != 0) return run;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int wstatus = 0;
  bool interrupted = false;
  while (::waitpid(pid, &wstatus, WNOHANG) == 0) {
    if (!interrupted && interrupt_when && interrupt_when(run.report)) {
      ::kill(pid, SIGINT);
      interrupted = true;
    }
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGINT);  // a clean stop still writes the report
      ::waitpid(pid, &wstatus, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  run.status = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : 128 + WTERMSIG(wstatus);
  std::ifstream o(out);
  run.output.assign(std::istreambuf_iterator<char>(o), {});
  std::ifstream s(run.report / "summary.json");
  if (s) run.summary = json::parse(s, nullptr, false);
  return run;
}

std::vector<int> goalsOf(const json& summary, const std::string& robot) {
  return summary["robots"][robot]["goals_reached"].get<std::vector<int>>();
}

/// Every consecutive visit is the next goal around the rectangle, starting at `start`.
void expectInOrderFrom(const std::vector<int>& goals, int start, const std::string& robot) {
  ASSERT_FALSE(goals.empty()) << robot;
  EXPECT_EQ(goals.front(), start) << robot;
  for (std::size_t i = 1; i < goals.size(); ++i) {
    EXPECT_EQ(goals[i], (goals[i - 1] + 1) % 4) << robot << " visit " << i << " skipped a goal";
  }
}

void expectNoCollision(const json& summary) {
  ASSERT_EQ(summary["closest_approach"].size(), 3u);
  for (const json& a : summary["closest_approach"]) {
    EXPECT_GE(a["distance"].get<double>(), a["min_allowed"].get<double>())
        << a["a"] << " and " << a["b"] << " at " << a["t"];
  }
}

void expectCleanStop(const json& summary) {
  for (const json& p : summary["processes"]) {
    EXPECT_EQ(p["exit"], "exit status 0") << p["host"];
  }
}

const json* findRecovery(const json& summary, const std::string& robot, const std::string& kind,
                         const std::string& action) {
  for (const json& r : summary["recoveries"]) {
    if (r["robot"] != robot || r["kind"] != kind) continue;
    for (const json& a : r["actions"]) {
      if (a.get<std::string>().find(action) != std::string::npos) return &r;
    }
  }
  return nullptr;
}

/// The same scenario run by `canopy test` (in process, virtual time): its summary.json.
json runInProcess(const std::string& test) {
  const fs::path report =
      fs::temp_directory_path() / ("canopy-test-e2e-" + test + "-" + std::to_string(::getpid()));
  fs::remove_all(report);
  const std::string command = std::string(CANOPY_BIN) + " test --report " + report.string() + " " +
                              (kPatrol / "tests" / (test + ".test.yaml")).string() + " > " +
                              report.string() + ".out 2>&1";
  if (std::system(command.c_str()) != 0) return json();
  for (const auto& entry : fs::directory_iterator(report)) {
    std::ifstream s(entry.path() / "summary.json");
    if (s) return json::parse(s, nullptr, false);
  }
  return json();
}

/// One meaning, two runners (docs/testing.md, "canopy test and canopy sim"): per robot, the
/// goals reached are the same and in the same order, as far as both runs went (they stop at
/// different times: canopy sim on wall-clock telemetry, canopy test at its first decision).
void expectSameGoals(const json& dds, const json& in_process) {
  ASSERT_TRUE(in_process.is_object()) << "canopy test wrote no summary";
  for (const char* robot : {"r1", "r2", "r3"}) {
    const std::vector<int> a = goalsOf(dds, robot);
    const std::vector<int> b = goalsOf(in_process, robot);
    const std::size_t common = std::min(a.size(), b.size());
    EXPECT_GE(common, 3u) << robot;
    EXPECT_EQ(std::vector<int>(a.begin(), a.begin() + static_cast<long>(common)),
              std::vector<int>(b.begin(), b.begin() + static_cast<long>(common)))
        << robot << ": canopy sim and canopy test reached other goals";
  }
}

/// One meaning across a planner restart (docs/testing.md): the same goals before the planner
/// went off; after it came back, the same patrol from the robot's first goal. In between a robot
/// may finish the goal it had once more than in canopy test, whose new planner reaches it the
/// instant it is on; over DDS that takes a discovery.
void expectSamePatrolAcrossARestart(const json& dds, const json& in_process,
                                    const std::string& robot, double off, double on) {
  const auto split = [&](const json& summary, double t_off, double t_on) {
    std::vector<int> before, after;
    for (const json& v : summary["robots"][robot]["visits"]) {
      const double t = v["t"];
      if (t < t_off) before.push_back(v["goal"]);
      if (t > t_on) after.push_back(v["goal"]);
    }
    return std::pair(before, after);
  };
  auto [dds_before, dds_after] = split(dds, off, on);
  auto [test_before, test_after] = split(in_process, 20.0, 25.0);  // planner-restart.yaml
  EXPECT_EQ(dds_before, test_before) << robot;
  ASSERT_FALSE(test_after.empty()) << robot;
  const int first = in_process["robots"][robot]["goals_reached"][0];
  ASSERT_EQ(test_after.front(), first) << robot << ": canopy test's new planner started elsewhere";
  if (!dds_after.empty() && dds_after.front() != first && !dds_before.empty()) {
    // The goal the robot had when its planner died, the next one around the rectangle.
    EXPECT_EQ(dds_after.front(), (dds_before.back() + 1) % 4) << robot;
    dds_after.erase(dds_after.begin());
  }
  const std::size_t common = std::min(dds_after.size(), test_after.size());
  EXPECT_GE(common, 4u) << robot;
  EXPECT_EQ(std::vector<int>(dds_after.begin(), dds_after.begin() + static_cast<long>(common)),
            std::vector<int>(test_after.begin(), test_after.begin() + static_cast<long>(common)))
      << robot << ": after the restart canopy sim and canopy test patrolled differently";
}

TEST(SimPatrol, TwoLapsEveryRobotReachesAllFourGoalsInItsOrder) {
  const SimRun run = runSim("laps", {"--laps", "2", "--domain", "180"});
  ASSERT_EQ(run.status, 0) << run.output;
  const json& s = run.summary;
  ASSERT_TRUE(s.is_object()) << run.output;
  EXPECT_EQ(s["stop_reason"], "laps");
  const std::pair<const char*, int> robots[] = {{"r1", 0}, {"r2", 1}, {"r3", 2}};
  for (const auto& [robot, start] : robots) {
    const std::vector<int> goals = goalsOf(s, robot);
    EXPECT_GE(goals.size(), 8u) << robot;
    expectInOrderFrom(goals, start, robot);
    EXPECT_GE(s["robots"][robot]["laps"].get<int>(), 2) << robot;
    EXPECT_TRUE(s["robots"][robot]["in_order"].get<bool>()) << robot;
  }
  expectNoCollision(s);
  expectCleanStop(s);
  for (const char* f : {"trajectories.svg", "summary.txt", "events.log", "tpu.trace", "r1.trace"}) {
    EXPECT_TRUE(fs::exists(run.report / f)) << f;
  }
  // The transition logs agree: r1's navigation server finished with success for every goal
  // reached but, possibly, the last: the run stops on the telemetry's "goal reached", which can
  // come a tick before the server's SUCCESS is logged.
  const std::size_t reached = goalsOf(s, "r1").size();
  const auto set = canopy::engine::TraceSet::load({(run.report / "r1.trace").string()});
  int successes = 0;
  for (const auto& r : set.records()) {
    successes += set.hosts()[0].paths[r.node] == "Fallback/navigate" &&
                 r.to == canopy::format::NodeStatus::Success;
  }
  EXPECT_GE(successes + 1, static_cast<int>(reached));
  EXPECT_GE(successes, 7);
  // canopy test's two-laps test: the same goals in the same order, no recovery, no client failure.
  const json in_process = runInProcess("two-laps");
  expectSameGoals(s, in_process);
  EXPECT_EQ(s["recoveries"].size(), 0u) << s["recoveries"].dump(1);
  EXPECT_EQ(in_process["recoveries"].size(), 0u) << in_process["recoveries"].dump(1);
  EXPECT_EQ(s["client_failures"].size(), 0u);
  EXPECT_EQ(in_process["client_failures"].size(), 0u);
}

TEST(SimPatrol, ADiscoveryServerTheLauncherStartsCarriesTheAgentsAndTheirTelemetry) {
  const SimRun run =
      runSim("discovery", {"--laps", "1", "--discovery", "server", "--domain", "185"});
  ASSERT_EQ(run.status, 0) << run.output;
  const json& s = run.summary;
  ASSERT_TRUE(s.is_object()) << run.output;
  EXPECT_EQ(s["discovery"].get<std::string>().rfind("127.0.0.1:", 0), 0u) << s["discovery"];
  EXPECT_EQ(s["stop_reason"], "laps");
  for (const char* robot : {"r1", "r2", "r3"}) {
    EXPECT_GE(s["robots"][robot]["laps"].get<int>(), 1) << robot;
  }
  expectNoCollision(s);
  expectCleanStop(s);
}

TEST(SimPatrol, ABlockedGoalClearsTheGlobalCostmapRetriesAndRunsTheRecoveryTree) {
  const SimRun run = runSim("blocked", {"--scenario", (kPatrol / "blocked-goal.yaml").string(),
                                        "--duration", "75s", "--domain", "181"});
  ASSERT_EQ(run.status, 0) << run.output;
  const json& s = run.summary;
  ASSERT_TRUE(s.is_object()) << run.output;
  // Planning towards the box failed, the global costmap was cleared and planning retried.
  const json* cleared = findRecovery(s, "r3", "task recovery", "ClearCostmap(map=global)");
  ASSERT_NE(cleared, nullptr) << s["recoveries"].dump(1);
  EXPECT_EQ((*cleared)["trigger"], "ComputePathToPose FAILURE");
  EXPECT_TRUE((*cleared)["retried"].get<bool>());
  // Then the task failed and r3's recovery tree ran.
  EXPECT_NE(findRecovery(s, "r3", "recovery tree", "Spin"), nullptr) << s["recoveries"].dump(1);
  // The box is gone at 40 s: r3 reaches goal 3 after that, without skipping it.
  const std::vector<int> goals = goalsOf(s, "r3");
  expectInOrderFrom(goals, 2, "r3");
  bool reached_late = false;
  for (const json& v : s["robots"]["r3"]["visits"]) {
    reached_late |= v["goal"] == 3 && v["t"].get<double>() > 40.0;
  }
  EXPECT_TRUE(reached_late) << s["robots"]["r3"]["visits"].dump();
  expectNoCollision(s);
  expectCleanStop(s);
  // canopy test's blocked-goal test: the same goals in order, and r3 ran the same kinds of
  // recovery for the same reason (how many times depends on planning time, wall clock in
  // canopy sim, and may differ).
  const json in_process = runInProcess("blocked-goal");
  expectSameGoals(s, in_process);
  const json* in_cleared =
      findRecovery(in_process, "r3", "task recovery", "ClearCostmap(map=global)");
  ASSERT_NE(in_cleared, nullptr) << in_process["recoveries"].dump(1);
  EXPECT_EQ((*in_cleared)["trigger"], "ComputePathToPose FAILURE");
  EXPECT_NE(findRecovery(in_process, "r3", "recovery tree", "Spin"), nullptr);
}

TEST(SimPatrol, ALowBatterySendsTheRobotBackToItsDock) {
  const SimRun run = runSim("battery", {"--scenario", (kPatrol / "low-battery.yaml").string(),
                                        "--duration", "40s", "--domain", "182"});
  ASSERT_EQ(run.status, 0) << run.output;
  const json& s = run.summary;
  ASSERT_TRUE(s.is_object()) << run.output;
  const json* home = findRecovery(s, "r1", "recovery tree", "BackUp");
  ASSERT_NE(home, nullptr) << s["recoveries"].dump(1);
  EXPECT_GE((*home)["start"].get<double>(), 8.0);
  // r1 ended at its dock (0.5, 1.0), charging; its trajectory's last point is there.
  const json& last = s["robots"]["r1"]["trajectory"].back();
  EXPECT_NEAR(last[1].get<double>(), 0.5, 0.2);
  EXPECT_NEAR(last[2].get<double>(), 1.0, 0.2);
  bool docked = false;
  for (const json& e : s["events"]) docked |= e["robot"] == "r1" && e["event"] == "docked";
  EXPECT_TRUE(docked);
  // The others were not affected.
  EXPECT_EQ(findRecovery(s, "r2", "recovery tree", "BackUp"), nullptr);
  expectInOrderFrom(goalsOf(s, "r2"), 1, "r2");
  expectCleanStop(s);
}

/// The power-cycle scenario over DDS, with `extra` options for canopy sim.
void checkPowerCycle(const std::string& name, std::vector<std::string> extra) {
  std::vector<std::string> args = {"--scenario", (kPatrol / "power-cycle.yaml").string(),
                                   "--duration", "70s"};
  args.insert(args.end(), extra.begin(), extra.end());
  const SimRun run = runSim(name, args);
  ASSERT_EQ(run.status, 0) << run.output;
  const json& s = run.summary;
  ASSERT_TRUE(s.is_object()) << run.output;
  double off = -1, on = -1;
  for (const json& e : s["events"]) {
    if (e["robot"] != "r3") continue;
    if (e["event"].get<std::string>().rfind("power_off", 0) == 0) off = e["t"];
    if (e["event"].get<std::string>().rfind("power_on", 0) == 0) on = e["t"];
  }
  ASSERT_GE(off, 10.0);
  ASSERT_GT(on, off);
  // The planner's client on r3 failed after the power cut, within the lease (and some slack for
  // a loaded machine), and not before it.
  double failed = -1;
  for (const json& f : s["client_failures"]) {
    if (f["robot"] == "r3" && f["t"].get<double>() >= off) {
      failed = f["t"];
      break;
    }
  }
  ASSERT_GE(failed, off) << s["client_failures"].dump(1);
  EXPECT_LE(failed - off, (kLease + 1.5) * kSpeed);
  // The mission went on: r1 reached goals while r3 was off. r2, behind r3 on the way to
  // (1, 5), found r3's body in its way and ran its recoveries, as in canopy test's run (the
  // clocks start when the fleet is ready, so the robots set off together, as there).
  const auto within = [&](double t) { return t > off && t < on; };
  bool r1_reached = false;
  for (const json& v : s["robots"]["r1"]["visits"]) r1_reached |= within(v["t"].get<double>());
  EXPECT_TRUE(r1_reached) << s["robots"]["r1"]["visits"].dump();
  bool r2_blocked = false;
  for (const json& e : s["events"]) {
    r2_blocked |=
        e["robot"] == "r2" && e["event"] == "follow_failed blocked" && within(e["t"].get<double>());
  }
  EXPECT_TRUE(r2_blocked) << s["events"].dump(1);
  // r3 came back as a second agent and reached goals again, still in its order.
  EXPECT_EQ(s["robots"]["r3"]["lives"], 2);
  bool rejoined = false;
  for (const json& v : s["robots"]["r3"]["visits"]) rejoined |= v["t"].get<double>() > on;
  EXPECT_TRUE(rejoined) << s["robots"]["r3"]["visits"].dump();
  expectInOrderFrom(goalsOf(s, "r3"), 2, "r3");
  EXPECT_TRUE(fs::exists(run.report / "r3.2.trace"));
  expectCleanStop(s);
  // Power as physics: r3's body stayed where it stopped (the launcher's `power_off at (x, y)`
  // is where its last sample put it), it came back there (`power_on at` the same pose), not at
  // its start pose, and its first sample of the new life is no farther from there than it can
  // drive since: the launcher meets the new agent's telemetry a discovery later, and by then
  // the planner's goal may have set it moving. Nobody drove into its body.
  std::string stopped_at, started_at;
  for (const json& e : s["events"]) {
    const std::string text = e["event"];
    if (e["robot"] == "r3" && text.rfind("power_off at ", 0) == 0) stopped_at = text.substr(13);
    if (e["robot"] == "r3" && text.rfind("power_on at ", 0) == 0) started_at = text.substr(12);
  }
  ASSERT_FALSE(stopped_at.empty()) << s["events"].dump(1);
  EXPECT_EQ(started_at, stopped_at);
  double x = 0, y = 0;
  ASSERT_EQ(std::sscanf(stopped_at.c_str(), "(%lf, %lf)", &x, &y), 2) << stopped_at;
  const json& trajectory = s["robots"]["r3"]["trajectory"];
  std::vector<double> last_before, first_after;
  for (const json& p : trajectory) {
    if (p[3] == 1) last_before = {p[1].get<double>(), p[2].get<double>()};
    if (p[3] == 2 && first_after.empty()) {
      first_after = {p[1].get<double>(), p[2].get<double>(), p[0].get<double>()};
    }
  }
  ASSERT_EQ(last_before.size(), 2u);
  ASSERT_EQ(first_after.size(), 3u) << trajectory.dump();
  EXPECT_LT(std::hypot(last_before[0] - x, last_before[1] - y), 0.3) << stopped_at;
  constexpr double kMaxSpeed = 0.5;  // examples/patrol/world.yaml
  EXPECT_LT(std::hypot(first_after[0] - x, first_after[1] - y),
            kMaxSpeed * (first_after[2] - on) + 0.1)
      << stopped_at << " " << trajectory.dump();
  expectNoCollision(s);
  // canopy test's power-cycle test: the same goals in the same order.
  expectSameGoals(s, runInProcess("power-cycle"));
}

// The scenario's network events reach the agents over DDS (their participants drop that share
// of what they send): r2, cut off from 20 s to 40 s, is lost within the lease and comes back.
TEST(SimPatrol, ScriptedLossBurstsCutARobotOffOverDdsAndItComesBack) {
  const fs::path scenario =
      fs::path(CANOPY_SOURCE_DIR) / "tests/sim/e2e/scenarios/loss-bursts.yaml";
  const SimRun run =
      runSim("bursts", {"--scenario", scenario.string(), "--duration", "75s", "--domain", "226"});
  ASSERT_EQ(run.status, 0) << run.output;
  const json& s = run.summary;
  ASSERT_TRUE(s.is_object()) << run.output;
  std::vector<std::string> told;
  for (const json& e : s["events"]) {
    if (e["event"].get<std::string>().rfind("network loss", 0) == 0) {
      told.push_back(e["robot"].get<std::string>() + " " + e["event"].get<std::string>());
    }
  }
  // The fleet at 10% from 5 s; r2 alone at 100% from 20 s, then back to the fleet's 10%.
  for (const char* want : {"tpu network loss 10%", "r1 network loss 10%", "r2 network loss 100%"}) {
    EXPECT_EQ(std::count(told.begin(), told.end(), want), 1) << want << "\n" << s["events"];
  }
  EXPECT_EQ(std::count(told.begin(), told.end(), "r2 network loss 10%"), 2) << s["events"];
  double failed = -1;
  for (const json& f : s["client_failures"]) {
    if (f["robot"] == "r2" && f["t"].get<double>() >= 20.0) {
      failed = f["t"];
      break;
    }
  }
  ASSERT_GE(failed, 20.0) << s["client_failures"].dump(1);
  EXPECT_LE(failed - 20.0, (kLease + 1.5) * kSpeed);
  bool back = false;
  for (const json& v : s["robots"]["r2"]["visits"]) back |= v["t"].get<double>() > 40.0;
  EXPECT_TRUE(back) << s["robots"]["r2"]["visits"].dump();
  expectCleanStop(s);
}

// The planner power-cycled while every robot drives (examples/patrol/planner-restart.yaml): its
// process is killed at 20 s and a new one starts at 25 s with a second transition log. No robot's
// task server is halted; the new planner picks each patrol up from its first goal; the same goals
// in the same order as canopy test's run of the same scenario.
TEST(SimPatrol, APlannerRestartedWhileEveryRobotDrivesPicksThePatrolUpAgain) {
  const SimRun run =
      runSim("planner-restart", {"--scenario", (kPatrol / "planner-restart.yaml").string(),
                                 "--laps", "2", "--domain", "188"});
  ASSERT_EQ(run.status, 0) << run.output;
  const json& s = run.summary;
  ASSERT_TRUE(s.is_object()) << run.output;
  EXPECT_EQ(s["stop_reason"], "laps");
  double off = -1, on = -1;
  for (const json& e : s["events"]) {
    if (e["robot"] == "tpu" && e["event"] == "power_off") off = e["t"];
    if (e["robot"] == "tpu" && e["event"] == "power_on") on = e["t"];
  }
  ASSERT_GE(off, 20.0) << s["events"].dump(1);
  ASSERT_GE(on, 25.0) << s["events"].dump(1);
  // Both of the planner's lives left a log that reads, and the second one has work after the
  // power_on: its clients sent goals again.
  ASSERT_TRUE(fs::exists(run.report / "tpu.2.trace"));
  const auto planner = canopy::engine::TraceSet::load(
      {(run.report / "tpu.trace").string(), (run.report / "tpu.2.trace").string()});
  EXPECT_TRUE(planner.warnings().empty());
  double last = 0;
  for (const auto& r : planner.records()) {
    last = std::max(last, std::chrono::duration<double>(r.time).count());
  }
  EXPECT_GT(last, on);
  double stop = -1;
  for (const json& e : s["events"]) {
    if (e["event"].get<std::string>().rfind("stop:", 0) == 0) stop = e["t"];
  }
  ASSERT_GT(stop, on);
  const json in_process = runInProcess("planner-restart");
  ASSERT_TRUE(in_process.is_object()) << "canopy test wrote no summary";
  for (const char* robot : {"r1", "r2", "r3"}) {
    EXPECT_GE(s["robots"][robot]["laps"].get<int>(), 2) << robot;
    EXPECT_EQ(s["robots"][robot]["lives"], 1) << robot;
    // A robot runs on without its planner: its task server was never halted (until the stop,
    // when the planner cancels its goals).
    const auto set =
        canopy::engine::TraceSet::load({(run.report / (std::string(robot) + ".trace")).string()});
    for (const auto& r : set.records()) {
      EXPECT_FALSE(std::chrono::duration<double>(r.time).count() < stop &&
                   set.path(r) == "Fallback/navigate" &&
                   r.from == canopy::format::NodeStatus::Running &&
                   r.to == canopy::format::NodeStatus::Idle)
          << robot << " halted at " << std::chrono::duration<double>(r.time).count() << " s";
    }
    expectSamePatrolAcrossARestart(s, in_process, robot, off, on);
  }
  // The patrol went on after the restart: r2 reached goal 1 again (as canopy test expects).
  bool r2_back = false;
  for (const json& v : s["robots"]["r2"]["visits"]) {
    r2_back |= v["goal"] == 1 && v["t"].get<double>() > on;
  }
  EXPECT_TRUE(r2_back) << s["robots"]["r2"]["visits"].dump();
  EXPECT_EQ(s["client_failures"].size(), 0u) << s["client_failures"].dump(1);
  expectNoCollision(s);
  expectCleanStop(s);
}

TEST(SimPatrol, ARobotPoweredOffFailsItsClientWithinTheLeaseAndRejoinsWhenBack) {
  checkPowerCycle("power", {"--domain", "183"});
}

// The three robots in one agent process: r3's power cut is `off r3` on its control pipe, and
// nothing the planner or the other robots see differs.
TEST(SimPatrol, ARobotOfASharedProcessPoweredOffAloneBehavesTheSame) {
  checkPowerCycle("power-shared", {"--domain", "225", "--robots-per-process", "3"});
}

}  // namespace

TEST(SimPatrol, CtrlCStopsEveryAgentCleanlyAndStillWritesTheReport) {
  // No --laps or --duration: only the interrupt ends it, sent once the planner is ready.
  const auto planner_running = [](const fs::path& report) {
    std::error_code error;
    return fs::file_size(report / "logs" / "tpu.stdout", error) > 0 && !error;
  };
  const SimRun run =
      runSim("interrupt", {"--domain", "184"}, std::chrono::seconds(120), planner_running);
  ASSERT_EQ(run.status, 0) << run.output;
  const json& s = run.summary;
  ASSERT_TRUE(s.is_object()) << run.output;
  EXPECT_EQ(s["stop_reason"], "interrupted");
  ASSERT_EQ(s["processes"].size(), 4u);
  expectCleanStop(s);
  EXPECT_TRUE(fs::exists(run.report / "trajectories.svg"));
}

namespace {

// `canopy sim --secure` (docs/security.md): a throwaway CA, a certificate per host and one for
// the launcher's telemetry reader, the bundle's signed permissions; every agent secured. The
// same patrol, the same outcome as without.
TEST(SimPatrol, TheWholeFleetRunsSecuredWithAThrowawayCa) {
  const SimRun run = runSim("secure", {"--secure", "--laps", "1", "--domain", "186"});
  ASSERT_EQ(run.status, 0) << run.output;
  const json& s = run.summary;
  ASSERT_TRUE(s.is_object()) << run.output;
  EXPECT_EQ(s["stop_reason"], "laps");
  for (const char* robot : {"r1", "r2", "r3"}) {
    EXPECT_GE(s["robots"][robot]["laps"].get<int>(), 1) << robot;
    EXPECT_TRUE(s["robots"][robot]["in_order"].get<bool>()) << robot;
  }
  expectNoCollision(s);
  expectCleanStop(s);
  for (const char* f :
       {"keys/ca.cert.pem", "keys/hosts/r1.cert.pem", "keys/hosts/sim_monitor.cert.pem",
        "bundle/security/governance.p7s", "bundle/security/permissions/tpu.p7s",
        "bundle/security/permissions/r3.p7s"}) {
    EXPECT_TRUE(fs::exists(run.report / f)) << f;
  }
  // Every agent ran secured.
  std::ifstream agents(run.report / "logs" / "r1.stderr");
  const std::string r1((std::istreambuf_iterator<char>(agents)), {});
  EXPECT_EQ(r1.find("refused"), std::string::npos) << r1;
}

}  // namespace
