// The action protocol over a lossy network (label dds; domains 121-124): both participants on
// Fast DDS's test UDPv4 transport dropping a share of every message they send once they have
// met (ParticipantOptions::network, a loss burst; docs/protocol.md "Lossy networks"). Every goal
// must still reach the server exactly once and succeed at the client; the goal latencies are
// printed, for docs/performance.md.

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <optional>
#include <thread>
#include <vector>

#include "canopy/dds/participant.h"
#include "canopy/engine/clock.h"
#include "canopy/engine/registry.h"
#include "canopy/engine/testing/scripted_nodes.h"
#include "canopy/engine/tree.h"
#include "canopy/format/tree_spec.h"
#include "through_the_transport.h"

namespace canopy::dds {
namespace {

using namespace std::chrono_literals;
using engine::GoalMessage;
using engine::GoalMessageKind;
using engine::ReplyKind;
using engine::ReplyMessage;
using format::Pose2D;

constexpr const char* kChannel = "/robot1/navigate";
constexpr int kGoals = 20;

ParticipantOptions lossy(std::uint32_t domain, std::uint8_t loss, const char* name) {
  testing::deliverThroughTheTransport();  // both participants are in this process
  ParticipantOptions o;
  o.domain_id = domain;
  o.name = name;
  o.network.loss = loss;
  return o;
}

/// A participant that loses nothing until it is given a loss burst (NetworkProfile::bursts).
ParticipantOptions bursty(std::uint32_t domain, const char* name) {
  ParticipantOptions o = lossy(domain, 0, name);
  o.network.bursts = true;
  return o;
}

/// A robot's server tree on its own thread: ServerRoot > Sequence(ScriptedAction "RS", store
/// the command in the state), as canopy_dds_peer's.
class Robot {
 public:
  explicit Robot(const ParticipantOptions& network)
      : participant_(network), endpoint_(participant_.makeServer(kChannel)) {
    directory_.addServer(kChannel, *endpoint_);
    engine::testing::registerScriptedNodes(registry_);
    format::TreeBuilder b("robot");
    b.slot("target", Pose2D{}).slot("pose", Pose2D{});
    b.channel(kChannel, format::ChannelRole::Server, {"target"}, {"pose"});
    b.serverRoot("serve", kChannel)
        .sequence("navigate")
        .user("drive", "ScriptedAction", {{"script", "\"RS\""}})
        .script("arrive", "load target; store pose")
        .end();
    engine::TreeOptions options;
    options.registry = &registry_;
    options.channels = &directory_;
    tree_ = std::make_unique<engine::Tree>(b.build(), options);
    drive_ = static_cast<std::uint32_t>(tree_->find("serve/navigate/drive"));
    ticking_ = std::thread([this] {
      while (!stop_) {
        tree_->tickOnce();
        tree_->wakeSignal().waitUntil(std::chrono::steady_clock::now() + 5ms);
      }
    });
  }
  ~Robot() { stop(); }
  void stop() {
    stop_ = true;
    if (ticking_.joinable()) ticking_.join();
  }
  /// How often the server started its subtree (after stop()).
  std::int64_t starts() const { return engine::testing::scriptCounters(*tree_, drive_)->starts; }
  DdsParticipant& participant() { return participant_; }

 private:
  DdsParticipant participant_;
  std::unique_ptr<DdsActionServer> endpoint_;
  engine::ChannelDirectory directory_;
  engine::NodeRegistry registry_;
  std::unique_ptr<engine::Tree> tree_;
  std::uint32_t drive_ = 0;
  std::atomic<bool> stop_{false};
  std::thread ticking_;
};

/// Sends kGoals goals one after the other, each once, and returns how long each took to
/// SUCCEEDED; a goal that failed or timed out ends the list. Both sides meet without loss, then
/// lose `loss` of what they send: what is measured is the protocol on a lossy link, not Fast
/// DDS 2.9's discovery (whose repair periods are not ours to set; a 30 s discovery deadline at
/// 30 % loss failed on a busy machine).
std::vector<std::chrono::microseconds> roundTrips(std::uint32_t domain, std::uint8_t loss,
                                                  Robot& robot) {
  DdsParticipant participant(bursty(domain, "lossy-planner"));
  auto client = participant.makeClient(kChannel);
  engine::WakeSignal wake;
  client->setWakeCallback([&] { wake.notify(); });
  EXPECT_TRUE(client->waitForServer(30s));
  participant.setBurstLoss(loss);
  robot.participant().setBurstLoss(loss);
  std::vector<std::chrono::microseconds> took;
  for (std::uint64_t goal = 1; goal <= kGoals; ++goal) {
    const auto sent = std::chrono::steady_clock::now();
    client->send(GoalMessage{goal, GoalMessageKind::Goal, {Pose2D{1.0 * goal, 2, 0}}});
    const auto deadline = sent + 30s;
    std::optional<ReplyKind> last;
    while (last != ReplyKind::Succeeded && std::chrono::steady_clock::now() < deadline) {
      ReplyMessage r;
      while (client->poll(r)) {
        if (r.goal_id != goal) continue;
        last = r.kind;
        EXPECT_NE(r.kind, ReplyKind::Failed) << "goal " << goal << " at " << int{loss} << "% loss";
        if (r.kind == ReplyKind::Failed) return took;
      }
      if (last != ReplyKind::Succeeded) wake.waitUntil(std::min(deadline, sent + 30s));
    }
    if (last != ReplyKind::Succeeded) {
      ADD_FAILURE() << "goal " << goal << " did not succeed within 30 s at " << int{loss}
                    << "% loss";
      return took;
    }
    took.push_back(std::chrono::duration_cast<std::chrono::microseconds>(
        std::chrono::steady_clock::now() - sent));
  }
  return took;
}

void everyGoalOnceAt(std::uint32_t domain, std::uint8_t loss) {
  Robot robot(bursty(domain, "lossy-robot"));
  std::vector<std::chrono::microseconds> took = roundTrips(domain, loss, robot);
  robot.stop();
  EXPECT_EQ(took.size(), static_cast<std::size_t>(kGoals));
  EXPECT_EQ(robot.starts(), kGoals) << "a goal reached the server more or less than once";
  if (took.empty()) return;
  std::sort(took.begin(), took.end());
  fmt::print("loss {}%: {} goals, latency median {:.1f} ms, p90 {:.1f} ms, max {:.1f} ms\n", loss,
             took.size(), took[took.size() / 2].count() / 1000.0,
             took[took.size() * 9 / 10].count() / 1000.0, took.back().count() / 1000.0);
}

// The profile reaches the transport: dropping everything, the two never even discover each
// other (the same pair without it matches in well under a second, as the next test shows).
TEST(LossyNetwork, AtFullLossNothingArrives) {
  Robot robot(lossy(124, 100, "lossy-robot"));
  DdsParticipant participant(lossy(124, 100, "lossy-planner"));
  auto client = participant.makeClient(kChannel);
  EXPECT_FALSE(client->waitForServer(2s));
  robot.stop();
  EXPECT_EQ(robot.starts(), 0);
}

TEST(LossyNetwork, WithoutLossEveryGoalArrivesOnce) {
  everyGoalOnceAt(121, 0);
}
TEST(LossyNetwork, AtTenPercentLossEveryGoalArrivesOnce) {
  everyGoalOnceAt(122, 10);
}
TEST(LossyNetwork, AtThirtyPercentLossEveryGoalArrivesOnce) {
  everyGoalOnceAt(123, 30);
}

}  // namespace
}  // namespace canopy::dds
