// An ExecutionObserver learns about ForEach instances (tree.h): which robots a ForEach has, and
// each instance's ticks and transitions under the body's node ids in the host tree, tick by
// tick on a mock clock.

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "canopy/engine/robot_directory.h"
#include "canopy/engine/tree.h"
#include "canopy/transport/in_process.h"
#include "test_support.h"

namespace canopy::engine {
namespace {

using namespace std::chrono_literals;
using S = NodeStatus;

/// `main/each` (node 1) is `for each r: Turtle { sequence { r.go(); check } }`: the body is
/// nodes 2-4 of the host tree, so an instance's root is node 2.
TreeSpec observedPlanner() {
  TreeBuilder b("tpu");
  b.slot("a1.n", std::int64_t{7});
  b.channel("~/go", ChannelRole::Client, {"a1.n"}, {});
  b.node(NodeKind::Sequence, "main");
  b.forEach("each", "Turtle");
  b.node(NodeKind::Sequence, "trip");
  b.actionClient("go", "~/go");
  b.alwaysSuccess("check");
  b.end();
  b.end();
  b.end();
  return b.build();
}

/// Writes what it sees as lines: "+t1" (started), "-t1" (stopped), "t1 3 IDLE>RUNNING" (an
/// instance's transition), "tpu 1 IDLE>RUNNING" (the host's).
class Recorder final : public ExecutionObserver {
 public:
  Recorder(std::string who, std::vector<std::string>& out) : who_(std::move(who)), out_(out) {}
  void onTicked(std::uint32_t node, NodeStatus) override { ticked.push_back(node); }
  void onHalted(std::uint32_t) override {}
  void onTransition(std::uint32_t node, NodeStatus from, NodeStatus to) override {
    out_.push_back(fmt::format("{} {} {}>{}", who_, node, toString(from), toString(to)));
  }
  ExecutionObserver* onInstanceStarted(std::uint32_t foreach, std::string_view robot,
                                       const Tree& instance) override {
    std::string statuses;
    for (std::uint32_t j = 0; j < instance.size(); ++j)
      statuses += statusLetter(instance.status(j));
    out_.push_back(fmt::format("+{} of {} {}", robot, foreach, statuses));
    auto& r = instances[std::string(robot)];
    r = std::make_unique<Recorder>(std::string(robot), out_);
    return r.get();
  }
  void onInstanceStopped(std::uint32_t foreach, std::string_view robot) override {
    out_.push_back(fmt::format("-{} of {}", robot, foreach));
    instances.erase(std::string(robot));
  }

  std::vector<std::uint32_t> ticked;
  std::map<std::string, std::unique_ptr<Recorder>> instances;

 private:
  std::string who_;
  std::vector<std::string>& out_;
};

/// The engine tests' fleet with this file's planner, and what the observers saw each round.
struct Fleet : FleetFixture {
  std::vector<std::string> seen;

  Fleet() { makePlanner(observedPlanner()); }
  /// One round (the planner ticks, then every robot); what the observers saw in it.
  std::vector<std::string> round() {
    seen.clear();
    FleetFixture::round();
    return seen;
  }
};

using Lines = std::vector<std::string>;

TEST(InstanceObserver, SeesInstancesStartTransitionAndStopWithTheirRobot) {
  Fleet f;
  Recorder host("tpu", f.seen);
  f.planner->setObserver(&host);
  f.startRobot("t1", "RRS");
  f.startRobot("t2", "R");

  // A status is set when a node's tick returns: a child's before its parent's.
  EXPECT_EQ(f.round(), (Lines{"tpu 1 IDLE>RUNNING", "tpu 0 IDLE>RUNNING"})) << "no robots yet";

  f.fleet.join("Turtle", "t1");
  EXPECT_EQ(f.round(), (Lines{"+t1 of 1 III", "t1 3 IDLE>RUNNING", "t1 2 IDLE>RUNNING"}))
      << "t1's instance, under the body's ids in the host tree (trip = 2, go = 3)";
  ASSERT_EQ(host.instances.count("t1"), 1u);
  EXPECT_EQ(host.instances["t1"]->ticked, (std::vector<std::uint32_t>{3, 2}));

  f.fleet.join("Turtle", "t2");
  EXPECT_EQ(f.round(), (Lines{"+t2 of 1 III", "t2 3 IDLE>RUNNING", "t2 2 IDLE>RUNNING"}));

  f.fleet.leave("Turtle", "t2");
  EXPECT_EQ(f.round(), (Lines{"t2 3 RUNNING>IDLE", "t2 2 RUNNING>IDLE", "-t2 of 1"}))
      << "halted, its transitions reported, then stopped";
  EXPECT_EQ(host.instances.count("t2"), 0u);

  // t1's action succeeds; its reply reaches the planner the round after.
  Lines all;
  for (int i = 0; i < 4; ++i) {
    for (const std::string& line : f.round()) all.push_back(line);
  }
  // The sequence resets its children as it completes; then the ForEach, every instance done,
  // resets the instance and succeeds.
  const Lines finished{"t1 3 RUNNING>SUCCESS", "t1 4 IDLE>SUCCESS",    "t1 3 SUCCESS>IDLE",
                       "t1 4 SUCCESS>IDLE",    "t1 2 RUNNING>SUCCESS", "t1 2 SUCCESS>IDLE",
                       "tpu 1 RUNNING>SUCCESS"};
  ASSERT_GE(all.size(), finished.size());
  EXPECT_EQ(Lines(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(finished.size())),
            finished)
      << "the instance's finish and its reset when every instance finished";
  EXPECT_EQ(host.instances.count("t1"), 1u) << "t1 is still live: its instance stays";
  f.planner->setObserver(nullptr);
}

TEST(InstanceObserver, OneSetLaterHearsOfTheInstancesThereAndTheOneReplacedThatTheyStopped) {
  Fleet f;
  f.startRobot("t1", "R");
  f.startRobot("t2", "R");
  f.fleet.join("Turtle", "t1");
  f.fleet.join("Turtle", "t2");
  f.round();
  f.round();
  Lines first_lines, second_lines;
  Recorder first("tpu", first_lines), second("tpu", second_lines);
  f.planner->setObserver(&first);
  EXPECT_EQ(first_lines, (Lines{"+t1 of 1 RRI", "+t2 of 1 RRI"})) << "with their statuses now";
  f.planner->setObserver(&second);
  EXPECT_EQ(first_lines, (Lines{"+t1 of 1 RRI", "+t2 of 1 RRI", "-t1 of 1", "-t2 of 1"}));
  EXPECT_TRUE(first.instances.empty());
  EXPECT_EQ(second_lines, (Lines{"+t1 of 1 RRI", "+t2 of 1 RRI"}));
  f.planner->setObserver(nullptr);
  EXPECT_TRUE(second.instances.empty());
  // Unobserved again: ticking reaches neither.
  f.fleet.leave("Turtle", "t1");
  first_lines.clear();
  second_lines.clear();
  f.round();
  EXPECT_TRUE(first_lines.empty());
  EXPECT_TRUE(second_lines.empty());
}

TEST(InstanceObserver, AnInstanceItDeclinesCostsNothingAndReportsNothing) {
  Fleet f;
  struct HostOnly final : ExecutionObserver {
    std::vector<std::uint32_t> nodes;
    void onTicked(std::uint32_t, NodeStatus) override {}
    void onHalted(std::uint32_t) override {}
    void onTransition(std::uint32_t node, NodeStatus, NodeStatus) override {
      nodes.push_back(node);
    }
  } host;
  f.planner->setObserver(&host);
  f.startRobot("t1", "R");
  f.fleet.join("Turtle", "t1");
  f.round();
  f.round();
  EXPECT_EQ(host.nodes, (std::vector<std::uint32_t>{1, 0})) << "the host's own nodes only";
  ASSERT_NE(f.planner->instance(1, "t1"), nullptr);
  EXPECT_EQ(f.planner->instance(1, "t1")->status(0), S::Running);
  f.planner->setObserver(nullptr);
}

}  // namespace
}  // namespace canopy::engine
