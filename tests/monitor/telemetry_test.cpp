// Tree telemetry and the channel observer over real DDS (domains 231, 232, 221 and 223), and the
// agent's TreePublisher batching a tree's transitions, its ForEach instances and its values.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <mutex>
#include <new>
#include <thread>
#include <vector>

#include "canopy/dds/channel_observer.h"
#include "canopy/dds/participant.h"
#include "canopy/dds/tree_telemetry.h"
#include "canopy/engine/clock.h"
#include "canopy/engine/robot_directory.h"
#include "canopy/engine/tree.h"
#include "tree_publisher.h"

namespace {
/// Heap allocations made by this thread (operator new below counts them).
thread_local std::uint64_t t_allocations = 0;
}  // namespace

void* operator new(std::size_t size) {
  ++t_allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
// g++ cannot see that this free() matches the malloc() in operator new above.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
#pragma GCC diagnostic pop

namespace canopy {
namespace {

using namespace std::chrono_literals;

dds::ParticipantOptions options(std::uint32_t domain, const char* name) {
  dds::ParticipantOptions o;
  o.domain_id = domain;
  o.name = name;
  o.partition = "monitor_test";
  return o;
}

template <class F>
bool waitFor(F condition, std::chrono::milliseconds timeout = 20s) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return condition();
}

struct Received {
  std::mutex mutex;
  std::vector<dds::TreeStatusSample> samples;
  std::size_t size() {
    std::lock_guard lock(mutex);
    return samples.size();
  }
};

TEST(TreeTelemetry, SampleReachesReaderInThePartition) {
  dds::DdsParticipant a(options(231, "writer")), b(options(231, "reader"));
  Received got;
  dds::TreeTelemetryReader reader(b, [&](const dds::TreeStatusSample& s) {
    std::lock_guard lock(got.mutex);
    got.samples.push_back(s);
  });
  dds::TreeTelemetryWriter writer(a);
  ASSERT_TRUE(waitFor([&] { return writer.matchedReaders() == 1; }));
  // Best-effort: write until one arrives.
  dds::TreeStatusSample s;
  s.host = "r1";
  s.seq = 1;
  s.time_ns = 42;
  s.transitions = 3;
  s.status = "RRSIF";
  ASSERT_TRUE(waitFor([&] {
    writer.write(s);
    return got.size() > 0;
  }));
  std::lock_guard lock(got.mutex);
  EXPECT_EQ(got.samples[0].host, "r1");
  EXPECT_EQ(got.samples[0].status, "RRSIF");
  EXPECT_EQ(got.samples[0].time_ns, 42);
  EXPECT_EQ(got.samples[0].transitions, 3u);
  EXPECT_GT(writer.sent().bytes, 5u);
}

TEST(ChannelObserver, SeesCommandAndStatusWithoutTakingPart) {
  dds::DdsParticipant client_side(options(232, "client")), server_side(options(232, "server")),
      watcher(options(232, "watcher"));
  std::mutex mutex;
  std::vector<dds::ChannelSample> seen;
  dds::ChannelObserver observer(watcher, {"/r1/navigate"}, [&](const dds::ChannelSample& s) {
    std::lock_guard lock(mutex);
    seen.push_back(s);
  });
  auto server = server_side.makeServer("/r1/navigate");
  auto client = client_side.makeClient("/r1/navigate");
  ASSERT_TRUE(client->waitForServer(20s));
  // The observer's readers match the client's command writer and the server's two writers.
  ASSERT_TRUE(waitFor([&] { return observer.matchedWriters() >= 3; }));
  // Best-effort readers: a sample written just as they match may miss them, so the client
  // sends goals (and the server answers RUNNING) until the observer has seen one of each.
  std::uint64_t next_goal = 7;
  auto last_send = std::chrono::steady_clock::now() - 1s;
  ASSERT_TRUE(waitFor([&] {
    if (std::chrono::steady_clock::now() - last_send > 200ms) {
      last_send = std::chrono::steady_clock::now();
      engine::GoalMessage goal;
      goal.kind = engine::GoalMessageKind::Goal;
      goal.goal_id = next_goal++;
      goal.command = {format::Value(format::Pose2D{1.0, 2.0, 0.5})};
      client->send(goal);
    }
    engine::GoalMessage taken;
    while (server->poll(taken)) {
      engine::ReplyMessage reply;
      reply.goal_id = taken.goal_id;
      reply.kind = engine::ReplyKind::Running;
      server->send(reply);
    }
    std::lock_guard lock(mutex);
    bool command = false, status = false;
    for (const auto& s : seen) {
      command |= s.topic == dds::ChannelSample::Topic::Command && s.values.size() == 1;
      status |=
          s.topic == dds::ChannelSample::Topic::Status && dds::channelSampleKind(s) == "RUNNING";
    }
    return command && status;
  }));
  std::lock_guard lock(mutex);
  for (const auto& s : seen) {
    if (s.topic != dds::ChannelSample::Topic::Command) continue;
    EXPECT_EQ(dds::channelSampleKind(s), "START");
    ASSERT_NE(s.values[0].get<format::Pose2D>(), nullptr);
    EXPECT_DOUBLE_EQ(s.values[0].get<format::Pose2D>()->y, 2.0);
  }
}

/// A tree that changes status every tick: a Repeat over a Delay-free toggle.
format::TreeSpec flippingTree() {
  format::TreeBuilder b("r1");
  b.slot("n", std::int64_t{0});
  b.node(format::NodeKind::Sequence, "root");
  b.script("count", "load n; push.i 1; add.i; store n");
  b.alwaysFailure("fail");
  b.end();
  return b.build();
}

TEST(TreePublisher, BatchesAtMostTenTimesASecondHoweverFastTheTreeTicks) {
  dds::DdsParticipant a(options(231, "agent")), b(options(231, "monitor"));
  Received got;
  dds::TreeTelemetryReader reader(b, [&](const dds::TreeStatusSample& s) {
    std::lock_guard lock(got.mutex);
    got.samples.push_back(s);
  });
  engine::SteadyClock clock;
  engine::TreeOptions to;
  to.clock = &clock;
  engine::Tree tree(flippingTree(), to);
  agent::TreePublisher publisher(a, tree, clock, nullptr);
  tree.setObserver(&publisher);
  ASSERT_TRUE(waitFor([&] { return got.size() > 0; }));  // the first sample, at start
  const std::size_t before = got.size();
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t ticks = 0;
  while (std::chrono::steady_clock::now() - start < 1500ms) {
    tree.tickOnce();  // every tick: root, count and fail each change status
    ++ticks;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  tree.setObserver(nullptr);
  ASSERT_TRUE(waitFor([&] { return got.size() > before; }));
  const std::size_t samples = got.size() - before;
  EXPECT_GT(ticks, 1000u);
  // 10 per second at most (one more for the period the loop ends in), whatever the tick rate.
  EXPECT_LE(static_cast<double>(samples), seconds * 10 + 2) << ticks << " ticks";
  std::lock_guard lock(got.mutex);
  const dds::TreeStatusSample& last = got.samples.back();
  EXPECT_EQ(last.host, "r1");
  EXPECT_EQ(last.status.size(), tree.size());
  EXPECT_GT(last.transitions, 0u);
}

/// main: Sequence(count, label, ForEach Turtle (Sequence trip(check))), a Pose2D, a string and
/// an opaque slot. Every tick `count` adds one to n, each robot's instance succeeds and, all
/// having finished, is reset: at a sample's time its nodes are IDLE, having finished SUCCESS.
format::TreeSpec forEachTree() {
  format::TreeBuilder b("tpu");
  b.slot("n", std::int64_t{0});
  b.slot("goal", format::Pose2D{1.0, 2.0, 0.5});
  b.slot("label", std::string("start"));
  b.opaqueSlot("path", "Path");
  b.node(format::NodeKind::Sequence, "main");
  b.script("count", "load n; push.i 1; add.i; store n");
  b.forEach("each", "Turtle");
  b.node(format::NodeKind::Sequence, "trip");
  b.alwaysSuccess("check");
  b.end();
  b.end();
  b.end();
  return b.build();
}

TEST(TreePublisher, SamplesCarryEachRobotsInstanceTheFinishedNodesAndTheSlotValues) {
  // Domain 221, a partition of its own: 240-249 are above what a participant accepts (232).
  auto opts = [](const char* name) {
    dds::ParticipantOptions o = options(221, name);
    o.partition = "monitor_test_instances";
    return o;
  };
  dds::DdsParticipant a(opts("agent")), b(opts("monitor"));
  Received got;
  dds::TreeTelemetryReader reader(b, [&](const dds::TreeStatusSample& s) {
    std::lock_guard lock(got.mutex);
    got.samples.push_back(s);
  });
  engine::SteadyClock clock;
  engine::RobotDirectory robots;
  robots.robots("Turtle").assign({"t1", "t2"});
  engine::TreeOptions to;
  to.clock = &clock;
  to.robots = &robots;
  engine::Tree tree(forEachTree(), to);
  agent::TreePublisher publisher(a, tree, clock, nullptr, 20ms, 200ms);
  tree.setObserver(&publisher);
  // The tree ticks on this thread, which is the only one to touch its blackboard.
  auto tick_until = [&](auto condition) {
    return waitFor([&] {
      tree.tickOnce();
      std::lock_guard lock(got.mutex);
      for (const auto& s : got.samples) {
        if (condition(s)) return true;
      }
      return false;
    });
  };
  ASSERT_EQ(tree.find("main/each"), 2) << "the samples below name the ForEach by this index";
  EXPECT_TRUE(tick_until([](const dds::TreeStatusSample& s) {
    return s.instances.size() == 2 && s.instances[0].robot == "t1" &&
           s.instances[1].robot == "t2" && s.instances[0].foreach_node == 2 &&
           s.instances[0].status == "II" && s.instances[0].finished == "SS" &&
           s.instances[1].finished == "SS";
  })) << "both robots' instances, reset (IDLE) after finishing SUCCESS";
  EXPECT_TRUE(tick_until([](const dds::TreeStatusSample& s) {
    return s.values.size() == 4 && s.values[1] == "(1.0, 2.0, 0.5)" && s.values[2] == "\"start\"" &&
           s.values[3].empty() && !s.values[0].empty() && s.values[0] != "0";
  })) << "n counted, the pose and the string in the tree format's syntax, the opaque slot empty";

  tree.blackboard().set("label", std::string("moved on"));
  EXPECT_TRUE(tick_until([](const dds::TreeStatusSample& s) {
    return s.values.size() == 4 && s.values[2] == "\"moved on\"";
  })) << "a changed value is published";

  robots.robots("Turtle").remove("t2");
  {
    std::lock_guard lock(got.mutex);
    got.samples.clear();
  }
  EXPECT_TRUE(tick_until([](const dds::TreeStatusSample& s) {
    return s.instances.size() == 1 && s.instances[0].robot == "t1";
  })) << "t2 left: its instance is gone from the samples";
  tree.setObserver(nullptr);
}

TEST(TreePublisher, TakingValuesThatDidNotChangeAllocatesNothingOnTheTickingThread) {
  dds::ParticipantOptions o = options(223, "agent");
  o.partition = "monitor_test_allocations";
  dds::DdsParticipant a(o);
  format::TreeBuilder b("r1");
  b.slot("n", std::int64_t{0});
  b.slot("label", std::string("longer than any small-string buffer, so a copy allocates"));
  b.slot("poses", std::vector<format::Pose2D>{{1, 2, 3}, {4, 5, 6}, {7, 8, 9}});
  b.slot("names", std::vector<std::string>{"first of the names, long enough to allocate", "b"});
  b.node(format::NodeKind::Sequence, "root");
  b.script("count", "load n; push.i 1; add.i; store n");
  b.alwaysSuccess("done");
  b.end();
  engine::SteadyClock clock;
  engine::TreeOptions to;
  to.clock = &clock;
  engine::Tree tree(b.build(), to);
  agent::TreePublisher publisher(a, tree, clock, nullptr, 20ms);
  tree.setObserver(&publisher);
  auto tick_for = [&](std::chrono::milliseconds span) {
    const auto end = std::chrono::steady_clock::now() + span;
    while (std::chrono::steady_clock::now() < end) {
      tree.tickOnce();
      std::this_thread::sleep_for(2ms);
    }
  };
  tick_for(200ms);  // the first copies of the strings and arrays are taken (and allocate)
  const std::uint64_t before = publisher.sent().messages;
  t_allocations = 0;
  tick_for(500ms);
  const std::uint64_t allocations = t_allocations;
  // n changed every tick, so every period's request was answered with a new sample.
  EXPECT_GE(publisher.sent().messages - before, 5u);
  EXPECT_EQ(allocations, 0u) << "the ticking thread compares the unchanged slots in place";
  tree.setObserver(nullptr);
}

}  // namespace
}  // namespace canopy
