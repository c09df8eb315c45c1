// Whole `canopy agent` processes over real DDS on loopback (label dds): a planner and three
// robots compiled from tests/agent/programs, with the node plugin work_nodes.cpp whose lines on
// stdout say what each robot is doing. Each test has its own DDS domain id (130-159).

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "agent_process.h"

namespace {

using canopy::agent::testing::ChildProcess;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

const std::string kCanopy = CANOPY_BIN;
const std::string kPlugin = CANOPY_WORK_NODES;
const fs::path kPrograms = CANOPY_AGENT_PROGRAMS;

/// Generous: the machine's two cores are shared with builds and other tests.
constexpr auto kStart = 20s;

std::string readFile(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Bundles compiled once for the whole suite, in a scratch directory.
class Agents : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch = fs::temp_directory_path() / ("canopy-agents-" + std::to_string(getpid()));
    fs::create_directories(scratch);
    run({"nodes", kPlugin, "-o", (scratch / "nodes.json").string()});
    compile(kPrograms / "fleet.task", scratch / "fleet");
    compile(kPrograms / "once.task", scratch / "once");
    compile(kPrograms / "join.task", scratch / "join");
  }
  static void TearDownTestSuite() { fs::remove_all(scratch); }

  static void run(std::vector<std::string> args, const fs::path& cwd = {}) {
    ChildProcess p(kCanopy, std::move(args), cwd);
    const int code = p.wait(60s);
    ASSERT_EQ(code, 0) << p.errText();
  }
  static void compile(const fs::path& program, const fs::path& out, const fs::path& cwd = {}) {
    // --nodes takes every value after it: it goes last.
    run({"compile", program.string(), "-o", out.string(), "--nodes",
         (scratch / "nodes.json").string()},
        cwd);
  }

  /// An agent of `bundle` for `host` on `domain`, with the plugin and a 1 s lease.
  static std::unique_ptr<ChildProcess> agent(const fs::path& bundle, const std::string& host,
                                             int domain, std::vector<std::string> extra = {},
                                             const fs::path& cwd = {}) {
    std::vector<std::string> args = {
        "agent",    bundle.string(), "--host",  host, "--domain", std::to_string(domain),
        "--plugin", kPlugin,         "--lease", "1s"};
    args.insert(args.end(), extra.begin(), extra.end());
    return std::make_unique<ChildProcess>(kCanopy, std::move(args), cwd);
  }
  static bool ready(ChildProcess& p, const std::string& host) {
    return p.waitForLine("canopy-agent: ready host=" + host, kStart);
  }

  static inline fs::path scratch;
};

/// `canopy agent BUNDLE --hosts r1,r2,r3` on `domain`: several robots in one process.
std::unique_ptr<ChildProcess> robotsInOneProcess(const fs::path& bundle, const std::string& hosts,
                                                 int domain, std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {
      "agent",    bundle.string(), "--hosts", hosts, "--domain", std::to_string(domain),
      "--plugin", kPlugin,         "--lease", "1s"};
  args.insert(args.end(), extra.begin(), extra.end());
  return std::make_unique<ChildProcess>(kCanopy, std::move(args));
}

TEST_F(Agents, RobotsSharingAProcessEachGetWorkAndAreSeenApart) {
  const fs::path bundle = scratch / "fleet";
  const fs::path logs = scratch / "shared-logs";
  fs::create_directories(logs);
  auto robots =
      robotsInOneProcess(bundle, "r1,r2,r3", 150, {"--log", (logs / "{host}.trace").string()});
  ASSERT_TRUE(robots->waitForLine("canopy-agent: ready hosts=r1,r2,r3", kStart))
      << robots->errText();
  auto tpu = agent(bundle, "tpu", 150);
  for (const char* r : {"r1", "r2", "r3"}) {
    EXPECT_TRUE(robots->waitForLine(std::string("work start ") + r, kStart)) << robots->errText();
    // Each robot has a presence of its own: the planner hears three robots of one pid.
    // (work reaches a robot through its channel, and its presence is discovered on its own.)
    EXPECT_TRUE(
        tpu->waitForError(fmt::format("robot {} joined (pid {})", r, robots->pid()), kStart))
        << tpu->errText();
  }
  EXPECT_EQ(robots->count("canopy-agent: ready host=r2"), 1);
  // Each is in its second job (1.5 s long) when the process is stopped.
  for (const char* r : {"r1", "r2", "r3"}) {
    ASSERT_TRUE(robots->waitForCount(std::string("work start ") + r, 2, kStart))
        << robots->errText();
  }
  robots->signal(SIGTERM);
  EXPECT_EQ(robots->wait(kStart), 0) << robots->errText();
  // A clean stop halts every robot's work, and each robot wrote its own log.
  for (const char* r : {"r1", "r2", "r3"}) {
    EXPECT_EQ(robots->count(std::string("work halted ") + r), 1) << robots->errText();
    EXPECT_GT(fs::file_size(logs / (std::string(r) + ".trace")), 0u);
  }
  tpu->signal(SIGTERM);
  EXPECT_EQ(tpu->wait(kStart), 0) << tpu->errText();
}

TEST_F(Agents, OneRobotOfASharedProcessLosesPowerAloneAndComesBack) {
  const fs::path bundle = scratch / "fleet";
  auto robots = robotsInOneProcess(bundle, "r1,r2,r3", 151, {"--power-control"});
  auto tpu = agent(bundle, "tpu", 151);
  ASSERT_TRUE(robots->waitForLine("work start r2", kStart)) << robots->errText();
  ASSERT_TRUE(tpu->waitForError("robot r2 joined", kStart)) << tpu->errText();
  ASSERT_TRUE(robots->send("off r2\n"));
  ASSERT_TRUE(robots->waitForLine("canopy-agent: off host=r2", kStart)) << robots->errText();
  const auto cut = std::chrono::steady_clock::now();
  // Found gone through its presence, within the lease (1 s) and a tick, like a killed process.
  ASSERT_TRUE(tpu->waitForLine("note lost r2", 10s)) << tpu->errText();
  EXPECT_LT(std::chrono::steady_clock::now() - cut, 3s);
  EXPECT_TRUE(tpu->waitForError("robot r2 left", 1s)) << tpu->errText();
  // A power cut halts nothing: the robot just stops. Its neighbours in the process work on.
  EXPECT_EQ(robots->count("work halted r2"), 0);
  const int done_r1 = robots->count("work done r1");
  EXPECT_TRUE(robots->waitForCount("work done r1", done_r1 + 1, kStart)) << robots->errText();
  EXPECT_TRUE(robots->waitForCount("work start r3", 2, kStart)) << robots->errText();
  // Switched on again: a new life, announced and ready, that the planner gives work.
  const int started_r2 = robots->count("work start r2");
  ASSERT_TRUE(robots->send("on r2\n"));
  EXPECT_TRUE(robots->waitForCount("canopy-agent: ready host=r2", 2, kStart)) << robots->errText();
  EXPECT_TRUE(robots->waitForCount("work start r2", started_r2 + 1, kStart)) << robots->errText();
  EXPECT_TRUE(tpu->waitForCount("note lost r2", 1, 1s));
  // Nonsense on the control line is refused with a reason, and changes nothing.
  ASSERT_TRUE(robots->send("off r9\nreboot r1\n"));
  EXPECT_TRUE(robots->waitForError("power control: `off r9`", kStart)) << robots->errText();
  EXPECT_TRUE(robots->waitForError("power control: `reboot r1`", kStart)) << robots->errText();
  robots->signal(SIGTERM);
  EXPECT_EQ(robots->wait(kStart), 0) << robots->errText();
  tpu->signal(SIGTERM);
  EXPECT_EQ(tpu->wait(kStart), 0) << tpu->errText();
}

TEST_F(Agents, ALossBurstOnTheControlLineCutsItsRobotsOffUntilItEnds) {
  const fs::path bundle = scratch / "fleet";
  auto robots =
      robotsInOneProcess(bundle, "r1,r2,r3", 153, {"--power-control", "--network-bursts"});
  auto tpu = agent(bundle, "tpu", 153);
  ASSERT_TRUE(robots->waitForLine("work start r1", kStart)) << robots->errText();
  // Each robot's presence is a writer of its own, discovered in no particular order: the
  // planner must have heard all three before a burst can make it lose them.
  for (const char* r : {"r1", "r2", "r3"}) {
    ASSERT_TRUE(tpu->waitForError(std::string("robot ") + r + " joined", kStart)) << tpu->errText();
  }
  // Everything the process sends is lost: the planner loses all three within the lease.
  ASSERT_TRUE(robots->send("network loss=100%\n"));
  ASSERT_TRUE(robots->waitForError("network: 100% of the messages sent are lost", kStart));
  for (const char* r : {"r1", "r2", "r3"}) {
    EXPECT_TRUE(tpu->waitForError(std::string("robot ") + r + " left", 10s)) << tpu->errText();
  }
  // The burst ends: they are heard again and get work again.
  const int started = robots->count("work start r2");
  ASSERT_TRUE(robots->send("network loss=0%\n"));
  EXPECT_TRUE(robots->waitForCount("work start r2", started + 1, kStart)) << robots->errText();
  EXPECT_TRUE(tpu->waitForCount("note lost r2", 1, 1s)) << tpu->errText();
  ASSERT_TRUE(robots->send("network loss=150%\n"));
  EXPECT_TRUE(robots->waitForError("power control: `network loss=150%`", kStart))
      << robots->errText();
  robots->signal(SIGTERM);
  EXPECT_EQ(robots->wait(kStart), 0) << robots->errText();
  tpu->signal(SIGTERM);
  EXPECT_EQ(tpu->wait(kStart), 0) << tpu->errText();
}

TEST_F(Agents, AClockStartedOnStdinStandsAtZeroUntilItsEpochLine) {
  const fs::path bundle = scratch / "fleet";
  auto robots = robotsInOneProcess(bundle, "r1,r2,r3", 154, {"--start-on-stdin"});
  auto tpu = agent(bundle, "tpu", 154, {"--start-on-stdin"});
  ASSERT_TRUE(ready(*tpu, "tpu")) << tpu->errText();
  // Goals go out at time 0, and a 1.5 s job does not end while time stands still.
  ASSERT_TRUE(robots->waitForLine("work start r1", kStart)) << robots->errText();
  std::this_thread::sleep_for(2500ms);
  EXPECT_EQ(robots->count("work done r1"), 0) << robots->errText();
  // One origin for both processes, as canopy sim gives it: the jobs end 1.5 s later.
  const auto origin = std::chrono::duration_cast<std::chrono::nanoseconds>(
                          std::chrono::steady_clock::now().time_since_epoch())
                          .count();
  const std::string line = fmt::format("epoch {}\n", origin);
  const auto sent = std::chrono::steady_clock::now();
  ASSERT_TRUE(robots->send(line));
  ASSERT_TRUE(tpu->send(line));
  EXPECT_TRUE(robots->waitForLine("work done r1", kStart)) << robots->errText();
  EXPECT_GE(std::chrono::steady_clock::now() - sent, 1400ms);
  // Its origin is given once; nonsense and power switches (no --power-control) are refused.
  ASSERT_TRUE(robots->send(line + "epoch soon\noff r1\n"));
  EXPECT_TRUE(robots->waitForError("the clock has started already", kStart)) << robots->errText();
  EXPECT_TRUE(robots->waitForError("control: `epoch soon`", kStart)) << robots->errText();
  EXPECT_TRUE(
      robots->waitForError("power switches and network bursts need --power-control", kStart))
      << robots->errText();
  robots->signal(SIGTERM);
  EXPECT_EQ(robots->wait(kStart), 0) << robots->errText();
  tpu->signal(SIGTERM);
  EXPECT_EQ(tpu->wait(kStart), 0) << tpu->errText();
  // An origin given twice over is refused.
  auto both = agent(bundle, "r1", 154, {"--start-on-stdin", "--epoch", "5"});
  EXPECT_EQ(both->wait(kStart), 2);
  EXPECT_TRUE(both->waitForError("give one", 1s)) << both->errText();
}

TEST_F(Agents, ASharedProcessRefusesAPlannerAmongItsHostsAndOneLogForAll) {
  const fs::path bundle = scratch / "fleet";
  auto with_planner = robotsInOneProcess(bundle, "r1,tpu", 152);
  EXPECT_EQ(with_planner->wait(kStart), 2);
  EXPECT_TRUE(with_planner->waitForError("the planner runs in a process of its own", 1s))
      << with_planner->errText();
  auto one_log = robotsInOneProcess(bundle, "r1,r2", 152, {"--log", "all.trace"});
  EXPECT_EQ(one_log->wait(kStart), 2);
  EXPECT_TRUE(one_log->waitForError("with several hosts, name each host's log with {host}", 1s))
      << one_log->errText();
  auto twice = robotsInOneProcess(bundle, "r1,r1", 152);
  EXPECT_EQ(twice->wait(kStart), 2);
  EXPECT_TRUE(twice->waitForError("host `r1` is named twice", 1s)) << twice->errText();
  auto unknown = robotsInOneProcess(bundle, "r1,r7", 152);
  EXPECT_EQ(unknown->wait(kStart), 2);
  EXPECT_TRUE(unknown->waitForError("has no host `r7`", 1s)) << unknown->errText();
  // One participant has one certificate, and r1's permissions would not grant r2's topics.
  auto bursts = robotsInOneProcess(bundle, "r1,r2", 152, {"--network-bursts"});
  EXPECT_EQ(bursts->wait(kStart), 2);
  EXPECT_TRUE(bursts->waitForError("add --power-control", 1s)) << bursts->errText();
  auto secured = robotsInOneProcess(bundle, "r1,r2", 152, {"--secure", scratch.string()});
  EXPECT_EQ(secured->wait(kStart), 2);
  EXPECT_TRUE(secured->waitForError("--secure runs one host per process", 1s))
      << secured->errText();
}

TEST_F(Agents, PlannerDrivesARobotAndExitsWithItsRootsStatus) {
  auto robot = agent(scratch / "once", "r1", 130);
  ASSERT_TRUE(ready(*robot, "r1")) << robot->errText();
  auto planner = agent(scratch / "once", "tpu", 130);
  ASSERT_TRUE(ready(*planner, "tpu")) << planner->errText();
  EXPECT_TRUE(robot->waitForLine("work start once", kStart)) << robot->errText();
  EXPECT_TRUE(robot->waitForLine("work done once", kStart));
  // The plugin sees the agent's participant (one per process, shared with plugins).
  EXPECT_TRUE(robot->waitForLine("work participant domain=130", kStart));
  EXPECT_TRUE(planner->waitForLine("note finished", kStart)) << planner->errText();
  EXPECT_EQ(planner->wait(kStart), 0) << planner->errText();
  // Exactly one ready line, then only the plugin's.
  EXPECT_EQ(planner->count("canopy-agent: ready host=tpu"), 1);
  robot->signal(SIGTERM);
  EXPECT_EQ(robot->wait(kStart), 0) << robot->errText();
}

TEST_F(Agents, AKilledRobotFailsWithinTheLeaseAndItsReplacementGetsWork) {
  const fs::path bundle = scratch / "fleet";
  auto r1 = agent(bundle, "r1", 131);
  auto r2 = agent(bundle, "r2", 131);
  auto r3 = agent(bundle, "r3", 131);
  auto tpu = agent(bundle, "tpu", 131);
  ASSERT_TRUE(r1->waitForLine("work start r1", kStart)) << r1->errText();
  ASSERT_TRUE(r2->waitForLine("work start r2", kStart)) << r2->errText();
  ASSERT_TRUE(r3->waitForLine("work start r3", kStart)) << r3->errText();
  // The planner watches a robot through its presence once it has heard from it (a robot that
  // dies before that is noticed only by the DDS channel, see docs/agents.md).
  ASSERT_TRUE(tpu->waitForError("robot r2 joined", kStart)) << tpu->errText();
  r2->killHard();
  const auto killed = std::chrono::steady_clock::now();
  ASSERT_TRUE(tpu->waitForLine("note lost r2", 10s)) << tpu->errText();
  const auto detected = std::chrono::steady_clock::now() - killed;
  // The lease is 1 s; allow the planner's tick and a loaded machine on top.
  EXPECT_LT(detected, 3s);
  // The others keep working meanwhile.
  EXPECT_TRUE(r1->waitForLine("work done r1", kStart));
  // A replacement with the same name rejoins and gets work; the planner was not restarted.
  auto again = agent(bundle, "r2", 131);
  EXPECT_TRUE(again->waitForLine("work start r2", kStart)) << again->errText();
  EXPECT_TRUE(again->waitForLine("work done r2", kStart)) << again->errText();
  EXPECT_TRUE(tpu->waitForError("robot r2 left", 1s)) << tpu->errText();
}

TEST_F(Agents, ARestartedPlannerResyncsInsteadOfRestartingWork) {
  const fs::path bundle = scratch / "fleet";
  auto r1 = agent(bundle, "r1", 132);
  auto r2 = agent(bundle, "r2", 132);
  auto r3 = agent(bundle, "r3", 132);
  auto tpu = agent(bundle, "tpu", 132);
  ASSERT_TRUE(r1->waitForLine("work start r1", kStart)) << r1->errText();
  tpu->killHard();
  auto tpu2 = agent(bundle, "tpu", 132);
  ASSERT_TRUE(ready(*tpu2, "tpu")) << tpu2->errText();
  // r1 finishes the goal it had: the new planner adopted it rather than sending a new one.
  ASSERT_TRUE(r1->waitForLine("work done r1", kStart)) << r1->errText();
  EXPECT_EQ(r1->count("work halted r1"), 0) << r1->errText();
  // Started once before it was done (counted by order, not at this moment: on a busy machine
  // the new planner's next job may already have started by now).
  const std::vector<std::string>& out = r1->outLines();
  const auto done = std::find(out.begin(), out.end(), "work done r1");
  EXPECT_EQ(std::count(out.begin(), done, "work start r1"), 1);
  // ...and then it gets its next job from the new planner.
  EXPECT_TRUE(r1->waitForCount("work start r1", 2, kStart)) << r1->errText();
  EXPECT_TRUE(r1->waitForCount("work done r1", 2, kStart)) << r1->errText();
}

TEST_F(Agents, ASecondAgentForOneHostIsRefused) {
  auto first = agent(scratch / "fleet", "r1", 133);
  ASSERT_TRUE(ready(*first, "r1")) << first->errText();
  auto second = agent(scratch / "fleet", "r1", 133);
  EXPECT_EQ(second->wait(kStart), 2) << second->errText();
  EXPECT_TRUE(second->waitForError("refused: host `r1` is already run by another live agent (pid " +
                                       std::to_string(first->pid()),
                                   1s))
      << second->errText();
  EXPECT_TRUE(first->waitForError(
      "a second agent for host `r1` appeared (pid " + std::to_string(second->pid()), kStart))
      << first->errText();
  // The incumbent keeps running.
  EXPECT_EQ(first->wait(500ms), -2);
}

TEST_F(Agents, ARobotWithAStaleBundleIsRefusedAndGetsNoWork) {
  // Compile the program, then change it and compile again: the first bundle is stale.
  const fs::path dir = scratch / "stale";
  fs::create_directories(dir);
  const std::string text = readFile(kPrograms / "once.task");
  std::ofstream(dir / "job.task") << text;
  compile("job.task", dir / "old", dir);
  std::string changed = text;
  changed.replace(changed.find("100ms"), 5, "200ms");
  std::ofstream(dir / "job.task") << changed;
  compile("job.task", dir / "new", dir);

  auto planner = agent(dir / "new", "tpu", 134, {}, dir);
  ASSERT_TRUE(ready(*planner, "tpu")) << planner->errText();
  auto robot = agent(dir / "old", "r1", 134, {}, dir);
  EXPECT_EQ(robot->wait(kStart), 2) << robot->errText();
  EXPECT_TRUE(robot->waitForError("refused: this robot's bundle differs from planner tpu's", 1s))
      << robot->errText();
  EXPECT_TRUE(robot->waitForError("r1's bundle is stale, recompile it", 1s)) << robot->errText();
  EXPECT_TRUE(planner->waitForError("refusing robot r1", kStart)) << planner->errText();
  EXPECT_TRUE(planner->waitForError("r1's bundle is stale", 1s)) << planner->errText();
  EXPECT_EQ(robot->count("work start once"), 0);
  // The planner still waits for a robot of its own bundle, which then gets the work.
  auto fresh = agent(dir / "new", "r1", 134, {}, dir);
  EXPECT_TRUE(fresh->waitForLine("work start once", kStart)) << fresh->errText();
  EXPECT_EQ(planner->wait(kStart), 0) << planner->errText();
}

TEST_F(Agents, SigtermAndSigintCancelRunningGoalsAndExitZero) {
  const fs::path bundle = scratch / "fleet";
  auto r1 = agent(bundle, "r1", 135);
  auto r2 = agent(bundle, "r2", 135);
  auto r3 = agent(bundle, "r3", 135);
  auto tpu = agent(bundle, "tpu", 135);
  ASSERT_TRUE(r1->waitForLine("work start r1", kStart)) << r1->errText();
  ASSERT_TRUE(r2->waitForLine("work start r2", kStart)) << r2->errText();
  // A robot interrupted halts the work it was doing, and the planner's job for it fails.
  r2->signal(SIGINT);
  EXPECT_EQ(r2->wait(kStart), 0) << r2->errText();
  EXPECT_EQ(r2->count("work halted r2"), 1) << r2->errText();
  EXPECT_TRUE(r2->waitForError("cancelling running goals", 1s)) << r2->errText();
  EXPECT_TRUE(tpu->waitForLine("note lost r2", 10s)) << tpu->errText();
  // The planner cancels its goals when it is stopped: the robot halts its work.
  ASSERT_TRUE(r1->waitForLine("work start r1", kStart));
  const int halted = r1->count("work halted r1");
  tpu->signal(SIGTERM);
  EXPECT_EQ(tpu->wait(kStart), 0) << tpu->errText();
  EXPECT_TRUE(r1->waitForLine("work halted r1", 5s)) << r1->errText();
  EXPECT_EQ(r1->count("work halted r1"), halted + 1);
  r3->signal(SIGTERM);
  EXPECT_EQ(r3->wait(kStart), 0) << r3->errText();
}

TEST_F(Agents, MalformedInputExitsTwoWithAClearMessage) {
  {
    ChildProcess p(kCanopy, {"agent", (scratch / "no-such-bundle").string(), "--host", "tpu"});
    EXPECT_EQ(p.wait(kStart), 2);
    EXPECT_TRUE(p.waitForError("manifest.json", 1s)) << p.errText();
  }
  {
    ChildProcess p(kCanopy, {"agent", (scratch / "once").string(), "--host", "nope"});
    EXPECT_EQ(p.wait(kStart), 2);
    EXPECT_TRUE(p.waitForError("has no host `nope` (its hosts: tpu, r1)", 1s)) << p.errText();
  }
  {
    ChildProcess p(kCanopy, {"agent", (scratch / "once").string(), "--host", "r1", "--transport",
                             "carrier-pigeon"});
    EXPECT_EQ(p.wait(kStart), 2);
    EXPECT_TRUE(p.waitForError("use udp or shm", 1s)) << p.errText();
  }
  {
    ChildProcess p(kCanopy, {"agent", (scratch / "once").string(), "--host", "r1", "--robot-type",
                             "Worker", "--name", "w9"});
    EXPECT_EQ(p.wait(kStart), 2);
    EXPECT_TRUE(
        p.waitForError("either --host NAME (or --hosts A,B) or --robot-type TYPE --name NAME", 1s))
        << p.errText();
  }
  {
    ChildProcess p(
        kCanopy, {"agent", (scratch / "once").string(), "--robot-type", "Worker", "--name", "w9"});
    EXPECT_EQ(p.wait(kStart), 2);
    EXPECT_TRUE(p.waitForError("robot type `Worker` is not open", 1s)) << p.errText();
  }
  {
    std::ofstream(scratch / "bad.json") << R"({"domain": "seven"})";
    ChildProcess p(kCanopy, {"agent", (scratch / "once").string(), "--host", "r1", "--config",
                             (scratch / "bad.json").string()});
    EXPECT_EQ(p.wait(kStart), 2);
    // CLI11 converts a config value as it does a command-line one.
    EXPECT_TRUE(p.waitForError("bad.json: `domain`: ", 1s)) << p.errText();
    EXPECT_NE(p.errText().find("seven"), std::string::npos) << p.errText();
  }
  {
    std::ofstream(scratch / "typo.json") << R"({"domain": 7, "tik": "10ms"})";
    ChildProcess p(kCanopy, {"agent", (scratch / "once").string(), "--host", "r1", "--config",
                             (scratch / "typo.json").string()});
    EXPECT_EQ(p.wait(kStart), 2);
    EXPECT_TRUE(
        p.waitForError("typo.json: unknown key `tik` (the keys are host, hosts, robot-type", 1s))
        << p.errText();
  }
  {
    std::ofstream(scratch / "tick.json") << R"({"tick": "10 ms"})";
    ChildProcess p(kCanopy, {"agent", (scratch / "once").string(), "--host", "r1", "--config",
                             (scratch / "tick.json").string()});
    EXPECT_EQ(p.wait(kStart), 2);
    EXPECT_TRUE(p.waitForError("--tick: `10 ms` is not a duration", 1s)) << p.errText();
  }
  {
    std::ofstream(scratch / "list.json") << R"({"view": [true, false]})";
    ChildProcess p(kCanopy, {"agent", (scratch / "once").string(), "--host", "r1", "--config",
                             (scratch / "list.json").string()});
    EXPECT_EQ(p.wait(kStart), 2);
    EXPECT_TRUE(p.waitForError("list.json: `view`: ", 1s)) << p.errText();
  }
}

TEST_F(Agents, AConfigFileSetsOptionsAndTheCommandLineWins) {
  // The config puts both agents on domain 136 and names the host; the robot's command line
  // overrides the host, so the config's `tpu` serves the planner and `r1` the robot.
  std::ofstream(scratch / "agent.json")
      << R"({"domain": 136, "host": "tpu", "plugin": [")" << kPlugin
      << R"("], "lease": "1s", "tick": "10ms", "set": {"who": "config"}})";
  const std::string config = (scratch / "agent.json").string();
  ChildProcess robot(kCanopy,
                     {"agent", (scratch / "once").string(), "--config", config, "--host", "r1"});
  ASSERT_TRUE(robot.waitForLine("canopy-agent: ready host=r1", kStart)) << robot.errText();
  ChildProcess planner(kCanopy, {"agent", (scratch / "once").string(), "--config", config});
  ASSERT_TRUE(planner.waitForLine("canopy-agent: ready host=tpu", kStart)) << planner.errText();
  EXPECT_TRUE(robot.waitForLine("work done once", kStart)) << robot.errText();
  EXPECT_EQ(planner.wait(kStart), 0) << planner.errText();
  robot.signal(SIGTERM);
  EXPECT_EQ(robot.wait(kStart), 0);
}

TEST_F(Agents, TheTransitionLogAndTheViewShowTheTree) {
  const std::string log = (scratch / "tpu.trace").string();
  auto robot = agent(scratch / "once", "r1", 137);
  auto planner = agent(scratch / "once", "tpu", 137, {"--log", log, "--view"});
  EXPECT_EQ(planner->wait(kStart), 0) << planner->errText();
  // Not a terminal: the view prints one plain line per status change.
  bool root_succeeded = false;
  for (const auto& l : planner->outLines()) {
    if (l.find("RUNNING -> SUCCESS") != std::string::npos && l.find("/") == std::string::npos) {
      root_succeeded = true;
    }
  }
  EXPECT_TRUE(root_succeeded);
  ChildProcess trace(kCanopy, {"trace", log});
  EXPECT_EQ(trace.wait(kStart), 0) << trace.errText();
  bool client_ran = false;
  for (const auto& l : trace.outLines()) {
    client_ran = client_ran || (l.find("tpu") != std::string::npos &&
                                l.find("RUNNING -> SUCCESS") != std::string::npos);
  }
  EXPECT_TRUE(client_ran);
  robot->signal(SIGTERM);
  EXPECT_EQ(robot->wait(kStart), 0);
}

TEST_F(Agents, RobotsOfAnOpenTypeJoinByNameAndGetWork) {
  const fs::path bundle = scratch / "join";
  auto tpu = agent(bundle, "tpu", 139);
  ASSERT_TRUE(ready(*tpu, "tpu")) << tpu->errText();
  const auto joiner = [&](const std::string& name) {
    return std::make_unique<ChildProcess>(
        kCanopy,
        std::vector<std::string>{"agent", bundle.string(), "--robot-type", "Worker", "--name", name,
                                 "--domain", "139", "--plugin", kPlugin, "--lease", "1s"});
  };
  auto w1 = joiner("w1");
  auto w2 = joiner("w2");
  EXPECT_TRUE(w1->waitForCount("work done job", 2, kStart)) << w1->errText() << tpu->errText();
  EXPECT_TRUE(w2->waitForCount("work done job", 2, kStart)) << w2->errText();
  // One leaves; the other keeps getting work.
  w1->signal(SIGTERM);
  EXPECT_EQ(w1->wait(kStart), 0) << w1->errText();
  const int done = w2->count("work done job");
  EXPECT_TRUE(w2->waitForCount("work done job", done + 2, kStart)) << w2->errText();
  EXPECT_TRUE(tpu->waitForError("robot w1 left", kStart)) << tpu->errText();
}

TEST_F(Agents, AgentsMeetThroughADiscoveryServer) {
  // The server binary itself: `fastdds discovery` is a Python wrapper whose child outlives a
  // SIGKILL of the wrapper.
  const std::string tool = "/usr/bin/fast-discovery-server";
  if (!fs::exists(tool)) GTEST_SKIP() << "fast-discovery-server (fastdds-tools) is not installed";
  const std::string port = std::to_string(20000 + getpid() % 20000);
  ChildProcess server(tool, {"-i", "0", "-l", "127.0.0.1", "-p", port});
  const std::vector<std::string> ds = {"--discovery-server", "127.0.0.1:" + port};
  auto robot = agent(scratch / "once", "r1", 138, ds);
  auto planner = agent(scratch / "once", "tpu", 138, ds);
  EXPECT_TRUE(robot->waitForLine("work done once", kStart)) << robot->errText();
  EXPECT_EQ(planner->wait(kStart), 0) << planner->errText();
  robot->signal(SIGTERM);
  EXPECT_EQ(robot->wait(kStart), 0);
}

}  // namespace
