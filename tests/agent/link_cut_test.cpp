// Cut links (issue 17 §4, label dds): whole `canopy agent` processes in two network namespaces
// joined by one veth pair, so the only way between them is that link, which the test takes down
// for 5 s (`ip link set ... down`) and brings back. First a robot's link (the robot alone on its
// side, the planner and the other robots on the other), then the planner's while every robot is
// busy. The policy under test (docs/agents.md, "Faults and what happens"): the planner's client
// fails within the lease, the robot finishes the goal it is running, and when the link is back
// the robot gets its next goal; no goal runs twice. The namespaces are the test's own (created
// and deleted by it) and so are the DDS domains (190, 191).

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "agent_process.h"
#include "canopy/engine/remote_channel.h"
#include "canopy/engine/transition_log.h"

namespace {

using canopy::agent::testing::ChildProcess;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

const std::string kCanopy = CANOPY_BIN;
const std::string kPlugin = CANOPY_WORK_NODES;
const fs::path kPrograms = CANOPY_AGENT_PROGRAMS;

constexpr auto kStart = 20s;
constexpr auto kCut = 5s;
/// The agents' liveliness and presence lease.
constexpr auto kLease = 1s;
/// What the planner may take beyond the lease to notice: its tick, and a loaded machine (the
/// same allowance as Agents.AKilledRobot...).
constexpr auto kNoticeSlack = 2s;

int shell(const std::string& command) {
  return std::system((command + " 2>&1").c_str());
}

std::string findIp() {
  for (const char* dir : {"/usr/sbin", "/sbin", "/usr/bin", "/bin"}) {
    const fs::path p = fs::path(dir) / "ip";
    if (fs::exists(p)) return p.string();
  }
  return {};
}

/// Two network namespaces, `planner side` and `robot side`, joined by a veth pair and nothing
/// else; each side's multicast goes out its end of the link (Fast DDS discovers by multicast).
/// Removed when destroyed.
class LinkedNamespaces {
 public:
  enum Side { PlannerSide = 0, RobotSide = 1 };

  LinkedNamespaces() {
    const std::string tag = std::to_string(getpid() % 100000);
    ns_[0] = "canopy_cut_p" + tag;
    ns_[1] = "canopy_cut_r" + tag;
    veth_[0] = "ccp" + tag;
    veth_[1] = "ccr" + tag;
    const std::string net = "10.214." + std::to_string(getpid() % 250) + ".";
    addr_[0] = net + "1";
    addr_[1] = net + "2";
  }
  ~LinkedNamespaces() {
    for (const auto& ns : ns_) shell(ip_ + " netns del " + ns + " >/dev/null");
  }
  LinkedNamespaces(const LinkedNamespaces&) = delete;
  LinkedNamespaces& operator=(const LinkedNamespaces&) = delete;

  /// Empty on success, else why the namespaces could not be made.
  std::string create() {
    if (ip_.empty()) return "no `ip` (iproute2): setup.sh installs it";
    if (shell(ip_ + " netns add " + ns_[0]) != 0 || shell(ip_ + " netns add " + ns_[1]) != 0) {
      return "`ip netns add` failed: network namespaces need root (CAP_SYS_ADMIN)";
    }
    if (shell(ip_ + " -n " + ns_[0] + " link add " + veth_[0] + " type veth peer name " + veth_[1] +
              " netns " + ns_[1]) != 0) {
      return "cannot create a veth pair";
    }
    for (int side : {0, 1}) {
      const std::string in = ip_ + " -n " + ns_[side];
      if (shell(in + " link set lo up") != 0 ||
          shell(in + " addr add " + addr_[side] + "/24 dev " + veth_[side]) != 0 ||
          !restore(static_cast<Side>(side))) {
        return "cannot configure namespace " + ns_[side];
      }
    }
    return {};
  }

  /// Takes `side`'s end of the link down: its routes through the link go with it.
  bool cut(Side side) {
    return shell(ip_ + " -n " + ns_[side] + " link set " + veth_[side] + " down") == 0;
  }
  /// Brings `side`'s end up again, with the multicast route that going down removed (as a robot
  /// that reconnects gets its network configuration back).
  bool restore(Side side) {
    const std::string in = ip_ + " -n " + ns_[side];
    return shell(in + " link set " + veth_[side] + " up multicast on") == 0 &&
           shell(in + " route replace 224.0.0.0/4 dev " + veth_[side]) == 0;
  }

  /// `canopy` with `args`, run inside `side`'s namespace.
  std::unique_ptr<ChildProcess> run(Side side, std::vector<std::string> args) const {
    std::vector<std::string> all = {"netns", "exec", ns_[side], kCanopy};
    all.insert(all.end(), args.begin(), args.end());
    return std::make_unique<ChildProcess>(ip_, std::move(all));
  }

 private:
  std::string ip_ = findIp();
  std::string ns_[2], veth_[2], addr_[2];
};

/// The goals (session and number) a robot's log says its server took in and replied SUCCEEDED
/// to; a robot of fleet.task serves one channel.
struct ServedGoals {
  std::vector<std::uint64_t> started;
  std::vector<std::uint64_t> succeeded;
};

ServedGoals servedGoals(const fs::path& log) {
  namespace engine = canopy::engine;
  const auto trace = engine::TraceSet::load({log.string()});
  EXPECT_TRUE(trace.warnings().empty());
  ServedGoals served;
  for (const engine::TraceMessage& m : trace.messages()) {
    if (m.event == engine::MessageEvent::ReceivedCommand &&
        m.kind == static_cast<std::uint8_t>(engine::GoalMessageKind::Goal)) {
      served.started.push_back(m.goal_id);
    } else if (m.event == engine::MessageEvent::SentReply &&
               m.kind == static_cast<std::uint8_t>(engine::ReplyKind::Succeeded)) {
      served.succeeded.push_back(m.goal_id);
    }
  }
  return served;
}

class LinkCut : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch = fs::temp_directory_path() / ("canopy-link-cut-" + std::to_string(getpid()));
    fs::create_directories(scratch);
    ChildProcess nodes(kCanopy, {"nodes", kPlugin, "-o", (scratch / "nodes.json").string()});
    ASSERT_EQ(nodes.wait(60s), 0) << nodes.errText();
    ChildProcess compile(
        kCanopy, {"compile", (kPrograms / "fleet.task").string(), "-o",
                  (scratch / "fleet").string(), "--nodes", (scratch / "nodes.json").string()});
    ASSERT_EQ(compile.wait(60s), 0) << compile.errText();
  }
  static void TearDownTestSuite() { fs::remove_all(scratch); }

  void SetUp() override {
    const std::string why = net_.create();
    // Not permitted is a skip (ctest shows it as one); on a root machine with iproute2 it runs.
    if (!why.empty()) GTEST_SKIP() << why;
  }

  std::unique_ptr<ChildProcess> agent(LinkedNamespaces::Side side, const std::string& host,
                                      int domain) {
    return net_.run(side, {"agent", (scratch / "fleet").string(), "--host", host, "--domain",
                           std::to_string(domain), "--plugin", kPlugin, "--lease", "1s", "--log",
                           (scratch / (host + std::to_string(domain) + ".trace")).string()});
  }
  fs::path log(const std::string& host, int domain) {
    return scratch / (host + std::to_string(domain) + ".trace");
  }

  /// Every goal `robot`'s log says it took in ran once: no goal id twice, as many `work start`
  /// lines as goals, each goal it finished replied to once. Returns the goals it took in.
  static void expectEachGoalRanOnce(ChildProcess& robot, const fs::path& robot_log,
                                    const std::string& name) {
    const ServedGoals served = servedGoals(robot_log);
    const auto& ids = served.started;
    EXPECT_EQ(std::set(ids.begin(), ids.end()).size(), ids.size()) << name << " took a goal twice";
    EXPECT_EQ(robot.count("work start " + name), static_cast<int>(ids.size()))
        << name << " started work other than once per goal";
    const auto& done = served.succeeded;
    EXPECT_EQ(std::set(done.begin(), done.end()).size(), done.size())
        << name << " finished a goal twice";
    EXPECT_EQ(robot.count("work done " + name), static_cast<int>(done.size()));
  }

  static inline fs::path scratch;
  LinkedNamespaces net_;
};

TEST_F(LinkCut, ARobotWhoseLinkIsCutFinishesItsGoalAndRejoinsWithoutRepeatingIt) {
  using Side = LinkedNamespaces::Side;
  constexpr int kDomain = 190;
  auto r1 = agent(Side::RobotSide, "r1", kDomain);
  auto r2 = agent(Side::PlannerSide, "r2", kDomain);
  auto tpu = agent(Side::PlannerSide, "tpu", kDomain);
  ASSERT_TRUE(tpu->waitForError("robot r1 joined", kStart)) << tpu->errText() << r1->errText();
  // Cut while a goal runs: at the start of a goal the planner sent after it watched r1.
  const int before = r1->count("work start r1");
  ASSERT_TRUE(r1->waitForCount("work start r1", before + 1, kStart)) << r1->errText();
  ASSERT_TRUE(net_.cut(Side::RobotSide));
  const auto cut = std::chrono::steady_clock::now();
  const int done_before = r1->count("work done r1");

  // The planner's client fails within the lease; the planner goes on (its fallback notes it).
  ASSERT_TRUE(tpu->waitForLine("note lost r1", kLease + kNoticeSlack)) << tpu->errText();
  EXPECT_LT(std::chrono::steady_clock::now() - cut, kLease + kNoticeSlack);
  std::printf("the planner noticed the cut after %lld ms (lease 1 s)\n",
              static_cast<long long>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                         std::chrono::steady_clock::now() - cut)
                                         .count()));
  // The robot finishes the goal it was running (1.5 s of work), alone; it is not halted.
  EXPECT_TRUE(r1->waitForCount("work done r1", done_before + 1, kCut - 1s)) << r1->errText();
  EXPECT_EQ(r1->count("work halted r1"), 0) << r1->errText();
  // The planner side carries on with r2 meanwhile.
  const int r2_done = r2->count("work done r2");
  EXPECT_TRUE(r2->waitForCount("work done r2", r2_done + 1, kCut - 1s)) << r2->errText();
  std::this_thread::sleep_until(cut + kCut);
  // Nothing more reached r1 while it was cut off.
  const int starts_while_cut = r1->count("work start r1");
  EXPECT_EQ(starts_while_cut, before + 1);

  ASSERT_TRUE(net_.restore(Side::RobotSide));
  // The robot rejoins and the mission continues: a new goal, finished.
  EXPECT_TRUE(tpu->waitForError("robot r1 left", 0s)) << tpu->errText();
  ASSERT_TRUE(r1->waitForCount("work start r1", starts_while_cut + 1, kStart)) << r1->errText();
  EXPECT_TRUE(r1->waitForCount("work done r1", done_before + 2, kStart)) << r1->errText();
  EXPECT_EQ(r1->count("work halted r1"), 0) << r1->errText();

  r1->signal(SIGTERM);
  ASSERT_EQ(r1->wait(kStart), 0) << r1->errText();
  expectEachGoalRanOnce(*r1, log("r1", kDomain), "r1");
}

TEST_F(LinkCut, ThePlannersLinkCutWhileEveryRobotIsBusy) {
  using Side = LinkedNamespaces::Side;
  constexpr int kDomain = 191;
  const std::vector<std::string> names = {"r1", "r2", "r3"};
  std::vector<std::unique_ptr<ChildProcess>> robots;
  for (const auto& name : names) robots.push_back(agent(Side::RobotSide, name, kDomain));
  auto tpu = agent(Side::PlannerSide, "tpu", kDomain);
  for (const auto& name : names) {
    ASSERT_TRUE(tpu->waitForError("robot " + name + " joined", kStart)) << tpu->errText();
  }
  // Every robot busy: the cut comes at a moment when each one is running a goal (a robot is
  // between goals for about a tick of its 1.5 s cycle).
  std::vector<int> starts(names.size()), dones(names.size());
  const auto busy = [&] {
    for (std::size_t i = 0; i < names.size(); ++i) {
      starts[i] = robots[i]->count("work start " + names[i]);
      dones[i] = robots[i]->count("work done " + names[i]);
      if (starts[i] <= dones[i]) return false;
    }
    return true;
  };
  const auto give_up = std::chrono::steady_clock::now() + kStart;
  while (!busy()) {
    ASSERT_LT(std::chrono::steady_clock::now(), give_up) << "the robots were never all busy";
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_TRUE(net_.cut(Side::PlannerSide));
  const auto cut = std::chrono::steady_clock::now();

  for (const auto& name : names) {
    EXPECT_TRUE(tpu->waitForLine("note lost " + name, kLease + kNoticeSlack)) << tpu->errText();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - cut, kLease + kNoticeSlack);
  std::printf("the planner noticed all three after %lld ms (lease 1 s)\n",
              static_cast<long long>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                         std::chrono::steady_clock::now() - cut)
                                         .count()));
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_TRUE(robots[i]->waitForCount("work done " + names[i], dones[i] + 1, kCut - 1s))
        << robots[i]->errText();
  }
  std::this_thread::sleep_until(cut + kCut);
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(robots[i]->count("work start " + names[i]), starts[i]) << "a goal during the cut";
  }
  ASSERT_TRUE(net_.restore(Side::PlannerSide));
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_TRUE(robots[i]->waitForCount("work start " + names[i], starts[i] + 1, kStart));
    EXPECT_TRUE(robots[i]->waitForCount("work done " + names[i], dones[i] + 2, kStart))
        << robots[i]->errText();
    EXPECT_EQ(robots[i]->count("work halted " + names[i]), 0) << robots[i]->errText();
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    robots[i]->signal(SIGTERM);
    ASSERT_EQ(robots[i]->wait(kStart), 0) << robots[i]->errText();
    expectEachGoalRanOnce(*robots[i], log(names[i], kDomain), names[i]);
  }
}

}  // namespace
