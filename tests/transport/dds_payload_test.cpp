// canopy's types start with a 512 B payload (dds::sizedToSamples, not their 2.7 MB bound): a
// sample many times that size must still arrive whole, both ways, and so must the small ones
// around it (label dds; domain 155). Two participants in this process, with Fast DDS's
// intraprocess delivery off, so that every sample goes through the transport and both sides'
// payload pools.

#include <gtest/gtest.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "canopy/dds/participant.h"
#include "canopy/engine/clock.h"
#include "through_the_transport.h"

namespace canopy::dds {
namespace {

using namespace std::chrono_literals;
using engine::GoalMessage;
using engine::GoalMessageKind;
using engine::ReplyKind;
using engine::ReplyMessage;
using format::Pose2D;
using format::Value;

constexpr const char* kChannel = "/robot1/inspect";

ParticipantOptions throughTheTransport(const char* name) {
  testing::deliverThroughTheTransport();
  ParticipantOptions o;
  o.domain_id = 155;
  o.name = name;
  return o;
}

/// Polls `poll` until it yields a message (of `goal`, when given), waking on `wake`; nullopt
/// after 5 s.
template <class Message, class Poll>
std::optional<Message> awaitGoal(std::optional<std::uint64_t> goal, engine::WakeSignal& wake,
                                 Poll poll) {
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  for (;;) {
    Message m;
    while (poll(m)) {
      if (!goal || m.goal_id == *goal) return m;
    }
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    wake.waitUntil(deadline);
  }
}

TEST(DdsPayloads, SamplesManyTimesTheFirstPayloadArriveWholeAndSoDoSmallOnesAfterThem) {
  DdsParticipant robot(throughTheTransport("payload-robot"));
  DdsParticipant planner(throughTheTransport("payload-planner"));
  auto server = robot.makeServer(kChannel);
  auto client = planner.makeClient(kChannel);
  engine::WakeSignal server_wake, client_wake;
  server->setWakeCallback([&] { server_wake.notify(); });
  client->setWakeCallback([&] { client_wake.notify(); });
  ASSERT_TRUE(client->waitForServer(10s));
  ASSERT_TRUE(server->waitForClient(10s));

  // The wire's bounds (fastddsgen's defaults): 100 elements a sequence, 255 characters a string.
  std::vector<std::string> labels;
  for (int i = 0; i < 100; ++i) labels.push_back(std::string(255, static_cast<char>('a' + i % 26)));
  std::vector<Pose2D> path;
  for (int i = 0; i < 33; ++i) path.push_back({0.5 * i, -0.25 * i, 0.01 * i});
  const std::vector<std::vector<Value>> samples = {
      {Value(Pose2D{1, 2, 3})},                  // fits the first payload
      {Value(labels), Value(path)},              // about 26 kB: fifty times it
      {Value(std::string("small again"))},       // the grown buffers serve small ones too
      {Value(labels), Value(std::int64_t{42})},  // and large ones once more
  };
  for (std::uint64_t goal = 1; goal <= samples.size(); ++goal) {
    const std::vector<Value>& sent = samples[goal - 1];
    client->send(GoalMessage{goal, GoalMessageKind::Goal, sent});
    // The server knows the goal by an id of its own (the client's session and goal).
    const auto command = awaitGoal<GoalMessage>(std::nullopt, server_wake,
                                                [&](GoalMessage& m) { return server->poll(m); });
    ASSERT_TRUE(command) << "goal " << goal << " never reached the server";
    EXPECT_EQ(command->command, sent) << "goal " << goal;
    server->send(ReplyMessage{command->goal_id, ReplyKind::Succeeded, sent});
    const auto reply = awaitGoal<ReplyMessage>(goal, client_wake,
                                               [&](ReplyMessage& m) { return client->poll(m); });
    ASSERT_TRUE(reply) << "goal " << goal << "'s reply never reached the client";
    EXPECT_EQ(reply->kind, ReplyKind::Succeeded);
    EXPECT_EQ(reply->state, sent) << "goal " << goal;
  }
}

}  // namespace
}  // namespace canopy::dds
