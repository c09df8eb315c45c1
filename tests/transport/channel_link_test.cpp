// The in-process channel on a lossy link (transport::ChannelLink, canopy test's loss bursts,
// docs/testing.md): what the link holds back arrives at its time and in order, a lost server
// is reported at once, and a restarted server (a robot's new life) has seen no goal.

#include <gtest/gtest.h>

#include <deque>

#include "canopy/engine/clock.h"
#include "canopy/engine/remote_channel.h"
#include "canopy/transport/in_process.h"

namespace canopy::transport {
namespace {

using namespace std::chrono_literals;
using engine::GoalMessage;
using engine::GoalMessageKind;
using engine::ReplyKind;
using engine::ReplyMessage;

/// A channel whose link delays each message by the next of `delays` (then 0).
struct LinkedChannel {
  explicit LinkedChannel(std::deque<engine::Duration> d) : delays(std::move(d)) {
    channel.setLink({&clock, [this] {
                       if (delays.empty()) return engine::Duration{0};
                       const engine::Duration next = delays.front();
                       delays.pop_front();
                       return next;
                     }});
  }
  void start(std::uint64_t id) { channel.client().send({id, GoalMessageKind::Goal, {}}); }
  std::vector<std::uint64_t> goalsTaken() {
    std::vector<std::uint64_t> ids;
    GoalMessage g;
    while (channel.server().poll(g)) ids.push_back(g.goal_id);
    return ids;
  }
  std::vector<ReplyKind> replies() {
    std::vector<ReplyKind> kinds;
    ReplyMessage r;
    while (channel.client().poll(r)) kinds.push_back(r.kind);
    return kinds;
  }
  engine::MockClock clock;
  std::deque<engine::Duration> delays;
  InProcessActionChannel channel{"/r1/navigate"};
};

TEST(ChannelLink, AHeldMessageArrivesAtItsTimeAndNothingOvertakesIt) {
  LinkedChannel c({300ms, 0ms});
  c.start(1);  // dropped, repaired 300 ms later
  c.start(2);  // through at once, but a reliable writer delivers in order
  EXPECT_TRUE(c.goalsTaken().empty());
  EXPECT_EQ(c.channel.nextArrival(), engine::Duration(300ms));
  c.clock.set(299ms);
  EXPECT_TRUE(c.goalsTaken().empty());
  c.clock.set(300ms);
  EXPECT_EQ(c.goalsTaken(), (std::vector<std::uint64_t>{1, 2}));
  EXPECT_EQ(c.channel.nextArrival(), std::nullopt);
}

TEST(ChannelLink, ALostServerIsReportedAtOnceAheadOfWhatTheLinkHolds) {
  LinkedChannel c({0ms, 500ms});
  c.start(7);
  ASSERT_EQ(c.goalsTaken(), (std::vector<std::uint64_t>{7}));
  c.channel.server().send({7, ReplyKind::Accepted, {}});  // held for 500 ms
  c.channel.loseServer();
  EXPECT_EQ(c.replies(), (std::vector<ReplyKind>{ReplyKind::ServerLost}));
  c.clock.set(500ms);
  EXPECT_EQ(c.replies(), (std::vector<ReplyKind>{ReplyKind::Accepted}));
}

TEST(ChannelLink, WithoutALinkEveryMessageArrivesAtOnce) {
  InProcessActionChannel channel("/r1/navigate");
  channel.client().send({1, GoalMessageKind::Goal, {}});
  GoalMessage g;
  EXPECT_TRUE(channel.server().poll(g));
  EXPECT_EQ(channel.nextArrival(), std::nullopt);
}

TEST(ChannelLink, ARestartedServerHasSeenNoGoal) {
  // A robot's new life is a new agent process: its server endpoint has a fresh filter, so the
  // planner's latched START reaches it again, as on DDS; and no resync state of the old life.
  InProcessActionChannel channel("/r1/navigate");
  GoalMessage g;
  channel.client().send({1, GoalMessageKind::Goal, {}});
  ASSERT_TRUE(channel.server().poll(g));
  channel.client().send({1, GoalMessageKind::Goal, {}});
  EXPECT_FALSE(channel.server().poll(g)) << "the same goal id twice runs once";
  channel.restartServer();
  channel.client().send({1, GoalMessageKind::Goal, {}});
  EXPECT_TRUE(channel.server().poll(g));
  EXPECT_EQ(g.goal_id, 1u);
}

}  // namespace
}  // namespace canopy::transport
