// The action protocol (docs/protocol.md) between this test process (the client) and a
// canopy_dds_peer process (the server), over real DDS on loopback. Each test has its own domain
// id so that ctest may run them in parallel. Every wait is for an event, with a timeout.

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <condition_variable>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <mutex>
#include <optional>
#include <thread>

#include "canopy/dds/participant.h"
#include "canopy/dds/qos.h"
#include "canopy/engine/clock.h"
#include "canopy_actionPubSubTypes.h"
#include "peer_process.h"

namespace canopy::dds {
namespace {

using namespace std::chrono_literals;
using engine::GoalMessage;
using engine::GoalMessageKind;
using engine::ReplyKind;
using engine::ReplyMessage;
using format::Pose2D;
using format::Value;
using testing::PeerProcess;

constexpr const char* kChannel = "/robot1/navigate";
constexpr auto kMatch = 10s;  // discovery is usually < 100 ms, rarely ~3 s

ParticipantOptions options(std::uint32_t domain) {
  ParticipantOptions o;
  o.domain_id = domain;
  o.name = "canopy_dds_tests";
  return o;
}

struct Client {
  explicit Client(std::uint32_t domain, ClientOptions co = {}, ChannelContract contract = {})
      : participant(options(domain)), endpoint(participant.makeClient(kChannel, co, contract)) {
    endpoint->setWakeCallback([this] { wake.notify(); });
  }
  /// The next reply for `goal`, skipping others; nullopt after `timeout`.
  std::optional<ReplyMessage> next(std::uint64_t goal, std::chrono::milliseconds timeout = 5s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      ReplyMessage r;
      while (endpoint->poll(r)) {
        if (r.goal_id == goal) return r;
      }
      if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
      wake.waitUntil(deadline);
    }
  }
  /// The statuses of `goal` up to and including `kind`; ends early (without `kind`) on timeout.
  /// Status is keep-last 1 per goal, so an ACCEPTED overtaken by RUNNING may never be seen.
  std::vector<ReplyKind> until(std::uint64_t goal, ReplyKind kind,
                               std::chrono::milliseconds timeout = 5s) {
    std::vector<ReplyKind> seen;
    while (seen.empty() || seen.back() != kind) {
      const auto r = next(goal, timeout);
      if (!r) break;
      seen.push_back(r->kind);
      last_state = r->state;
    }
    return seen;
  }
  void start(std::uint64_t goal, Value target = Pose2D{3, 4, 0}) {
    endpoint->send(GoalMessage{goal, GoalMessageKind::Goal, {std::move(target)}});
  }
  void cancel(std::uint64_t goal) {
    endpoint->send(GoalMessage{goal, GoalMessageKind::Cancel, {}});
  }
  DdsParticipant participant;
  std::unique_ptr<DdsActionClient> endpoint;
  engine::WakeSignal wake;
  std::vector<Value> last_state;
};

bool endsWith(const std::vector<ReplyKind>& seen, ReplyKind kind) {
  return !seen.empty() && seen.back() == kind;
}

PeerProcess server(std::uint32_t domain, const char* script, const char* digest = nullptr) {
  std::vector<std::string> args{"server", std::to_string(domain), kChannel, script};
  if (digest) args.emplace_back(digest);
  return PeerProcess(std::move(args));
}

ReplyKind kindOf(const std::optional<ReplyMessage>& r) {
  return r ? r->kind : static_cast<ReplyKind>(255);
}

TEST(DdsProtocol, GoalIsAcceptedAndSucceedsWithTheServersState) {
  auto peer = server(101, "RS");
  ASSERT_TRUE(peer.waitForLine("ready", kMatch));
  Client c(101);
  ASSERT_TRUE(c.endpoint->waitForServer(kMatch));
  c.start(1);
  const auto seen = c.until(1, ReplyKind::Succeeded);
  ASSERT_TRUE(endsWith(seen, ReplyKind::Succeeded));
  EXPECT_EQ(c.last_state, (std::vector<Value>{Value(Pose2D{3, 4, 0})}));
  for (ReplyKind k : seen) EXPECT_NE(k, ReplyKind::Failed);
}

// Every goal is a new instance of the keyed status topic: a channel must keep
// serving past Fast DDS's default limit of 10 instances.
TEST(DdsProtocol, AChannelServesManyGoalsInARow) {
  auto peer = server(110, "S");
  ASSERT_TRUE(peer.waitForLine("ready", kMatch));
  Client c(110);
  ASSERT_TRUE(c.endpoint->waitForServer(kMatch));
  for (std::uint64_t goal = 1; goal <= 40; ++goal) {
    c.start(goal);
    const auto seen = c.until(goal, ReplyKind::Succeeded);
    if (!endsWith(seen, ReplyKind::Succeeded)) {
      peer.sawLine("", 100ms);  // collect what the robot printed
      std::string robot;
      for (const auto& l : peer.lines()) robot += l + "\n";
      FAIL() << "goal " << goal << ": " << seen.size() << " replies; the robot printed:\n" << robot;
    }
  }
}

TEST(DdsProtocol, AGoalOfTheWrongTypeIsRejected) {
  auto peer = server(102, "S");
  ASSERT_TRUE(peer.waitForLine("ready", kMatch));
  Client c(102);
  ASSERT_TRUE(c.endpoint->waitForServer(kMatch));
  c.start(1, Value(1.5));
  EXPECT_EQ(kindOf(c.next(1)), ReplyKind::Rejected);
  c.start(2);  // the server keeps serving
  EXPECT_TRUE(endsWith(c.until(2, ReplyKind::Succeeded), ReplyKind::Succeeded));
}

TEST(DdsProtocol, CancelFromTheClientHaltsTheServersSubtree) {
  auto peer = server(103, "R");
  ASSERT_TRUE(peer.waitForLine("ready", kMatch));
  Client c(103);
  ASSERT_TRUE(c.endpoint->waitForServer(kMatch));
  c.start(1);
  ASSERT_TRUE(peer.waitForLine("start 1", 5s));
  ASSERT_TRUE(endsWith(c.until(1, ReplyKind::Running), ReplyKind::Running));
  c.cancel(1);
  EXPECT_TRUE(peer.waitForLine("halt 1", 5s));
  EXPECT_TRUE(endsWith(c.until(1, ReplyKind::Canceled), ReplyKind::Canceled));
}

TEST(DdsProtocol, ACancelBeforeItsGoalMeansTheGoalNeverStarts) {
  auto peer = server(104, "R");
  ASSERT_TRUE(peer.waitForLine("ready", kMatch));
  Client c(104);
  ASSERT_TRUE(c.endpoint->waitForServer(kMatch));
  c.cancel(1);
  ASSERT_FALSE(c.next(1, 300ms)) << "a cancel of an unknown goal is not answered";
  c.start(1);
  EXPECT_EQ(c.until(1, ReplyKind::Canceled), (std::vector<ReplyKind>{ReplyKind::Canceled}));
  c.start(2);  // a marker: once goal 2 starts, goal 1 would have started before it
  EXPECT_TRUE(endsWith(c.until(2, ReplyKind::Running), ReplyKind::Running));
  ASSERT_TRUE(peer.waitForLine("start 1", 5s));
  for (const auto& line : peer.lines()) EXPECT_NE(line, "start 2");
}

TEST(DdsProtocol, TheSameGoalIdSentTwiceRunsOnce) {
  auto peer = server(105, "RRRRS");
  ASSERT_TRUE(peer.waitForLine("ready", kMatch));
  Client c(105);
  ASSERT_TRUE(c.endpoint->waitForServer(kMatch));
  c.start(1);
  ASSERT_TRUE(peer.waitForLine("start 1", 5s));
  c.start(1);
  const auto seen = c.until(1, ReplyKind::Succeeded);
  ASSERT_TRUE(endsWith(seen, ReplyKind::Succeeded));
  EXPECT_LE(std::count(seen.begin(), seen.end(), ReplyKind::Accepted), 1);
  EXPECT_LE(std::count(seen.begin(), seen.end(), ReplyKind::Running), 1);
  c.start(2);
  ASSERT_TRUE(peer.waitForLine("start 2", 5s));
  for (const auto& line : peer.lines()) EXPECT_NE(line, "halt 1");
}

TEST(DdsProtocol, ANewGoalPreemptsTheRunningOne) {
  auto peer = server(106, "R");
  ASSERT_TRUE(peer.waitForLine("ready", kMatch));
  Client c(106);
  ASSERT_TRUE(c.endpoint->waitForServer(kMatch));
  c.start(1);
  ASSERT_TRUE(peer.waitForLine("start 1", 5s));
  c.start(2);
  EXPECT_TRUE(peer.waitForLine("halt 1", 5s));
  EXPECT_TRUE(peer.sawLine("start 2", 5s));
  EXPECT_TRUE(endsWith(c.until(1, ReplyKind::Canceled), ReplyKind::Canceled));
  EXPECT_TRUE(endsWith(c.until(2, ReplyKind::Running), ReplyKind::Running));
}

TEST(DdsProtocol, AKilledServerFailsTheRunningGoalWithinTheLease) {
  auto peer = server(107, "R");
  ASSERT_TRUE(peer.waitForLine("ready", kMatch));
  Client c(107);
  ASSERT_TRUE(c.endpoint->waitForServer(kMatch));
  c.start(1);
  ASSERT_TRUE(endsWith(c.until(1, ReplyKind::Running), ReplyKind::Running));
  const auto killed = std::chrono::steady_clock::now();
  peer.killHard();
  const auto lost = c.next(1, 5s);
  const auto took = std::chrono::steady_clock::now() - killed;
  ASSERT_EQ(kindOf(lost), ReplyKind::ServerLost);
  const auto lease = c.participant.options().liveliness_lease;
  EXPECT_LE(took, lease + 500ms);
  RecordProperty("detected_ms", static_cast<int>(took / 1ms));
}

// Statuses are latched (transient-local), but a client takes only those of goals it sent: a
// client that reuses a session (never do that; leave it 0) does not mistake an old goal's status
// for its own.
TEST(DdsProtocol, AStatusOfAGoalTheClientNeverSentIsDropped) {
  auto peer = server(108, "S");
  ASSERT_TRUE(peer.waitForLine("ready", kMatch));
  {
    Client c(108, ClientOptions{77});
    ASSERT_TRUE(c.endpoint->waitForServer(kMatch));
    c.start(5);
    ASSERT_TRUE(endsWith(c.until(5, ReplyKind::Succeeded), ReplyKind::Succeeded));
  }
  Client again(108, ClientOptions{77});
  ASSERT_TRUE(again.endpoint->waitForServer(kMatch));
  EXPECT_FALSE(again.next(5, 1s)) << "the latched status of goal 5 was delivered";
  again.start(6);  // and the endpoint keeps working
  EXPECT_TRUE(endsWith(again.until(6, ReplyKind::Succeeded), ReplyKind::Succeeded));
}

// Planner restart (docs/protocol.md): the planner process is killed while the robot's action
// runs; the robot keeps running it (a client's lost liveliness cancels nothing), and a restarted
// planner, whose first goal has the same command, resumes that goal: the action starts once.
TEST(DdsProtocol, ARestartedPlannerResumesTheRunningGoalInsteadOfRestartingIt) {
  // 250 ticks of RUNNING, 5 s at the server's 20 ms period at most: long enough for a kill and a
  // restart, even if the restarted planner's discovery takes its 3 s worst case.
  auto peer = server(111, (std::string(250, 'R') + "S").c_str());
  ASSERT_TRUE(peer.waitForLine("ready", kMatch));
  {
    PeerProcess first({"planner", "111", kChannel, "3", "4"});
    ASSERT_TRUE(first.waitForLine("ready", kMatch));
    ASSERT_TRUE(peer.waitForLine("start 1", 5s));
    first.killHard();
  }
  // The planner's writers lose their liveliness after its 1 s lease: nothing may halt.
  EXPECT_FALSE(peer.waitForLine("halt 1", 1500ms)) << "the robot canceled the planner's goal";
  PeerProcess second({"planner", "111", kChannel, "3", "4"});
  ASSERT_TRUE(second.waitForLine("ready", kMatch));
  EXPECT_TRUE(second.waitForLine("done success 3 4", 15s));
  EXPECT_EQ(second.wait(), 0);
  for (const auto& line : peer.lines()) {
    EXPECT_NE(line, "start 2") << "the restarted planner started the action again";
    EXPECT_NE(line, "halt 1");
  }
}

// A restarted planner whose first goal differs gets it run: resync adopts equal commands only.
TEST(DdsProtocol, ARestartedPlannerWithAnotherCommandPreemptsTheRunningGoal) {
  auto peer = server(112, "R");
  ASSERT_TRUE(peer.waitForLine("ready", kMatch));
  {
    PeerProcess first({"planner", "112", kChannel, "3", "4"});
    ASSERT_TRUE(first.waitForLine("ready", kMatch));
    ASSERT_TRUE(peer.waitForLine("start 1", 5s));
    first.killHard();
  }
  Client c(112);
  ASSERT_TRUE(c.endpoint->waitForServer(kMatch));
  c.start(1, Pose2D{5, 6, 0});
  EXPECT_TRUE(peer.waitForLine("halt 1", 5s));
  EXPECT_TRUE(peer.sawLine("start 2", 5s));
  EXPECT_TRUE(endsWith(c.until(1, ReplyKind::Running), ReplyKind::Running));
}

// A goal that already succeeded is not run again by a restarted planner: it gets SUCCEEDED and
// the server's state at once.
TEST(DdsProtocol, ARestartedPlannerAdoptsAGoalThatAlreadySucceeded) {
  auto peer = server(113, "RS");
  ASSERT_TRUE(peer.waitForLine("ready", kMatch));
  {
    Client first(113);
    ASSERT_TRUE(first.endpoint->waitForServer(kMatch));
    first.start(1, Pose2D{7, 8, 0});
    ASSERT_TRUE(endsWith(first.until(1, ReplyKind::Succeeded), ReplyKind::Succeeded));
  }
  PeerProcess second({"planner", "113", kChannel, "7", "8"});
  EXPECT_TRUE(second.waitForLine("done success 7 8", 15s));
  EXPECT_EQ(second.wait(), 0);
  for (const auto& line : peer.lines()) EXPECT_NE(line, "start 2");
}

// A raw reader of a channel's state topic x_i, with canopy's QoS: what an observer (or a
// late-joining tool) sees.
class StateTopicReader final : public eprosima::fastdds::dds::DataReaderListener {
 public:
  explicit StateTopicReader(std::uint32_t domain) {
    namespace fdds = eprosima::fastdds::dds;
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    participant_ = factory->create_participant(domain, fdds::PARTICIPANT_QOS_DEFAULT);
    type_.register_type(participant_);
    auto* topic = participant_->create_topic(std::string(kChannel) + "/state",
                                             type_.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    auto* sub = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    reader_ = sub->create_datareader(topic, actionReaderQos(std::chrono::milliseconds(1000)), this);
  }
  ~StateTopicReader() override {
    participant_->delete_contained_entities();
    eprosima::fastdds::dds::DomainParticipantFactory::get_instance()->delete_participant(
        participant_);
  }
  void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
    canopy_wire::StateSample s;
    eprosima::fastdds::dds::SampleInfo info;
    while (r->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard lock(mutex_);
      samples_.push_back(s);
      cv_.notify_all();
    }
  }
  /// Waits until `n` samples arrived; all of them.
  std::vector<canopy_wire::StateSample> waitFor(std::size_t n, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, timeout, [&] { return samples_.size() >= n; });
    return samples_;
  }

 private:
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::TypeSupport type_{new canopy_wire::StateSamplePubSubType()};
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<canopy_wire::StateSample> samples_;
};

// x_i on its own topic, keyed by goal id, on change only: nothing while the goal runs, the
// server's state once when it ends, latched for a reader that joins later.
TEST(DdsProtocol, TheStateTopicCarriesTheServersStateOnChangeOnly) {
  auto peer = server(114, "RRRRRRRRRRS");
  ASSERT_TRUE(peer.waitForLine("ready", kMatch));
  StateTopicReader observer(114);
  Client c(114, ClientOptions{14});
  ASSERT_TRUE(c.endpoint->waitForServer(kMatch));
  c.start(1, Pose2D{3, 4, 0});
  ASSERT_TRUE(endsWith(c.until(1, ReplyKind::Succeeded), ReplyKind::Succeeded));
  EXPECT_EQ(c.last_state, (std::vector<Value>{Value(Pose2D{3, 4, 0})}));
  const auto seen = observer.waitFor(1, 5s);
  ASSERT_EQ(seen.size(), 1u) << "one state sample per goal whose state changed";
  EXPECT_EQ(seen[0].goal_id(), (14ull << 32) | 1);
  ASSERT_EQ(seen[0].values().size(), 1u);
  EXPECT_EQ(seen[0].values()[0].floats(), (std::vector<double>{3, 4, 0}));
  EXPECT_EQ(observer.waitFor(2, 300ms).size(), 1u) << "nothing more after the goal ended";
  StateTopicReader late(114);
  const auto latched = late.waitFor(1, 10s);
  ASSERT_EQ(latched.size(), 1u) << "the state is latched (transient-local)";
  EXPECT_EQ(latched[0].goal_id(), (14ull << 32) | 1);
}

ChannelContract poseContract(std::uint64_t digest) {
  const format::ValueType pose{format::BaseType::Pose2D, false};
  return ChannelContract{digest, {pose}, {pose}};
}

// Contracts (docs/protocol.md): a server with the contract of bundle 0xc0ffee drops commands of
// another bundle and ill-typed goals with a logged reason, and keeps serving its own bundle.
TEST(DdsProtocol, AServerDropsCommandsOfAnotherBundleOrOfTheWrongTypes) {
  auto peer = server(115, "S", "0xc0ffee");
  ASSERT_TRUE(peer.waitForLine("ready", kMatch));
  Client stale(115, ClientOptions{}, poseContract(0xbad));
  ASSERT_TRUE(stale.endpoint->waitForServer(kMatch));
  stale.start(1);
  EXPECT_TRUE(peer.sawLineContaining("it comes from bundle 0x0000000000000bad", 5s));
  EXPECT_FALSE(stale.next(1, 300ms));
  Client own(115, ClientOptions{}, poseContract(0xc0ffee));
  ASSERT_TRUE(own.endpoint->waitForServer(kMatch));
  own.start(1, Value(1.5));
  EXPECT_TRUE(peer.sawLineContaining("value 0 of type float where the contract has pose", 5s));
  EXPECT_FALSE(own.next(1, 300ms)) << "an ill-typed goal is dropped, not rejected";
  own.start(2);
  EXPECT_TRUE(endsWith(own.until(2, ReplyKind::Succeeded), ReplyKind::Succeeded));
  EXPECT_EQ(own.last_state, (std::vector<Value>{Value(Pose2D{3, 4, 0})}));
  for (const auto& line : peer.lines()) EXPECT_NE(line, "start 2") << "a dropped goal ran";
}

// The client side of a contract: statuses of another bundle (here: a server without contract,
// digest 0) are dropped and never reach the engine.
TEST(DdsProtocol, AClientDropsStatusesOfAnotherBundle) {
  auto peer = server(116, "S");
  ASSERT_TRUE(peer.waitForLine("ready", kMatch));
  Client c(116, ClientOptions{}, poseContract(0xc0ffee));
  ASSERT_TRUE(c.endpoint->waitForServer(kMatch));
  c.start(1);
  ASSERT_TRUE(peer.waitForLine("start 1", 5s)) << "a server without contract checks nothing";
  EXPECT_FALSE(c.next(1, 1s));
}

// Discovery server (docs/protocol.md): a local `fastdds discovery` server on its own loopback
// port; a robot and a planner process that know only its address do an action round trip. Without
// a server at that address they never meet: they do not fall back to multicast.
TEST(DdsProtocol, AgentsThatKnowOnlyADiscoveryServerMeetThroughIt) {
#ifndef CANOPY_FAST_DISCOVERY_SERVER
  GTEST_SKIP() << "fast-discovery-server (Debian's fastdds-tools) is not installed";
#else
  const std::vector<std::string> env{"CANOPY_DDS_DISCOVERY_SERVER=127.0.0.1:21117"};
  {
    PeerProcess lonely(CANOPY_DDS_PEER, {"planner", "117", kChannel, "3", "4"}, env);
    auto robot = PeerProcess(CANOPY_DDS_PEER, {"server", "117", kChannel, "RS"}, env);
    ASSERT_TRUE(robot.waitForLine("ready", kMatch));
    EXPECT_FALSE(lonely.waitForLine("ready", 3s)) << "they met without the discovery server";
  }
  PeerProcess discovery(CANOPY_FAST_DISCOVERY_SERVER,
                        {"-i", "0", "-l", "127.0.0.1", "-p", "21117"});
  ASSERT_TRUE(discovery.sawLineContaining("Server is running", kMatch));
  PeerProcess robot(CANOPY_DDS_PEER, {"server", "117", kChannel, "RS"}, env);
  ASSERT_TRUE(robot.waitForLine("ready", kMatch));
  PeerProcess planner(CANOPY_DDS_PEER, {"planner", "117", kChannel, "3", "4"}, env);
  ASSERT_TRUE(planner.waitForLine("ready", kMatch));
  EXPECT_TRUE(planner.waitForLine("done success 3 4", 10s));
  EXPECT_EQ(planner.wait(), 0);
#endif
}

TEST(DdsProtocol, MalformedAndUnknownMessagesAreDroppedAndTheServerKeepsRunning) {
  auto peer = server(109, "S");
  ASSERT_TRUE(peer.waitForLine("ready", kMatch));
  namespace fdds = eprosima::fastdds::dds;
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  auto* raw = factory->create_participant(109, fdds::PARTICIPANT_QOS_DEFAULT);
  ASSERT_TRUE(raw);
  fdds::TypeSupport type(new canopy_wire::CommandSamplePubSubType());
  type.register_type(raw);
  auto* topic = raw->create_topic(std::string(kChannel) + "/command", type.get_type_name(),
                                  fdds::TOPIC_QOS_DEFAULT);
  auto* pub = raw->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  fdds::DataWriterQos wq = fdds::DATAWRITER_QOS_DEFAULT;
  wq.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  wq.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
  auto* writer = pub->create_datawriter(topic, wq);
  ASSERT_TRUE(writer);
  Client c(109, ClientOptions{9});
  ASSERT_TRUE(c.endpoint->waitForServer(kMatch));
  for (int i = 0; i < 200 &&
                  [&] {
                    fdds::PublicationMatchedStatus s;
                    writer->get_publication_matched_status(s);
                    return s.current_count == 0;
                  }();
       ++i) {
    std::this_thread::sleep_for(10ms);  // polling the matched status, not a fixed delay
  }
  canopy_wire::CommandSample bad_kind;
  bad_kind.goal_id((9ull << 32) | 1);
  bad_kind.kind(7);
  writer->write(&bad_kind);
  canopy_wire::CommandSample bad_value;
  bad_value.goal_id((9ull << 32) | 2);
  canopy_wire::WireValue v;
  v.base(42);
  bad_value.inputs().push_back(v);
  writer->write(&bad_value);
  canopy_wire::CommandSample unknown_cancel;
  unknown_cancel.goal_id((9ull << 32) | 3);
  unknown_cancel.kind(1);
  writer->write(&unknown_cancel);
  c.start(4);
  EXPECT_TRUE(endsWith(c.until(4, ReplyKind::Succeeded), ReplyKind::Succeeded));
  EXPECT_FALSE(c.next(1, 100ms));
  EXPECT_FALSE(c.next(2, 100ms));
  raw->delete_contained_entities();
  factory->delete_participant(raw);
}

}  // namespace
}  // namespace canopy::dds
