// canopy_dds_bench: what canopy's action protocol costs over Fast DDS, measured against a raw
// Fast DDS ping-pong in the same run (docs/performance.md, "Agents over DDS").
//
//   canopy_dds_bench [--domain D] [--n N] [--warmup W] [--seconds S] [--goals-per-pair K]
//
// The binary forks/execs itself as the peer ("canopy_dds_bench peer D"), which echoes raw pings
// and serves two canopy action channels: /bench/act answers ACCEPTED, RUNNING and SUCCEEDED at
// once; /bench/hold answers ACCEPTED and RUNNING and ends a goal only when it is canceled. The
// parent talks to the peer's stdin/stdout to read the server's traffic counters.
//
// 1. raw: N reliable, keep-last 1, transient-local round trips of a CommandSample that carries
//    one Pose2D (the same wire type and size as the action's command and final status).
// 2. action: N goals through DdsActionClient/DdsActionServer, from send() to the SUCCEEDED
//    reply; both sides are driven by the endpoints' wake callbacks (a WakeSignal, as the tick
//    loop is), then poll().
//    Raw and action round trips alternate one by one, so that both see the same load.
// 3. traffic: the endpoints' sent() counters per action, and per second while idle and while a
//    goal stays RUNNING; plus the UDP datagrams the network namespace sent meanwhile.

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "canopy/dds/participant.h"
#include "canopy/dds/qos.h"
#include "canopy/engine/clock.h"
#include "canopy/engine/remote_channel.h"
#include "canopy_actionPubSubTypes.h"

namespace {

using namespace canopy;
using namespace std::chrono_literals;
namespace fdds = eprosima::fastdds::dds;
namespace cdds = canopy::dds;
using Clock = std::chrono::steady_clock;

const std::string kActChannel = "/bench/act";
const std::string kHoldChannel = "/bench/hold";
const std::string kPingTopic = "canopy_bench_ping";
const std::string kPongTopic = "canopy_bench_pong";
const format::Pose2D kTarget{1.5, -2.25, 0.5};
constexpr auto kMatchTimeout = 15s;
constexpr auto kReplyTimeout = 5s;  // a lost datagram waits for the next heartbeat (3 s)

// ---------------------------------------------------------------------------------------------
// Raw Fast DDS: the same participant settings and endpoint QoS as transport/dds/src.

fdds::DomainParticipantQos rawParticipantQos() {
  fdds::DomainParticipantQos qos;
  qos.name("canopy_dds_bench_raw");
  qos.transport().use_builtin_transports = false;
  qos.transport().user_transports.push_back(
      std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  discovery.initial_announcements.count = 10;
  discovery.initial_announcements.period = eprosima::fastrtps::Duration_t(0, 20'000'000);
  discovery.leaseDuration_announcementperiod = eprosima::fastrtps::Duration_t(0, 500'000'000);
  return qos;
}

/// What canopy puts on the wire for a command of one Pose2D (wire_values.cpp: base 5, x y yaw).
canopy_wire::CommandSample rawSample(std::uint64_t seq) {
  canopy_wire::WireValue v;
  v.base(5);
  v.is_array(false);
  v.floats({kTarget.x, kTarget.y, kTarget.yaw});
  canopy_wire::CommandSample s;
  s.goal_id(seq);
  s.kind(0);
  s.inputs({v});
  return s;
}

/// One participant writing CommandSamples on `out` and reading them on `in`. The echo side
/// writes every sample it reads back; the other side waits for the echo of its own sample.
class RawLink final : public fdds::DataReaderListener {
 public:
  RawLink(std::uint32_t domain, const std::string& out, const std::string& in, bool echo)
      // Sized as canopy's endpoints size it, so that the two sides allocate alike.
      : echo_(echo),
        type_(canopy::dds::sizedToSamples(new canopy_wire::CommandSamplePubSubType())) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    participant_ = factory->create_participant(domain, rawParticipantQos());
    if (!participant_) throw std::runtime_error("raw: no participant");
    type_.register_type(participant_);
    auto* out_topic =
        participant_->create_topic(out, type_.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    auto* in_topic = participant_->create_topic(in, type_.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    if (!out_topic || !in_topic || !publisher_ || !subscriber_) {
      throw std::runtime_error("raw: no topic, publisher or subscriber");
    }
    writer_ = publisher_->create_datawriter(out_topic,
                                            canopy::dds::actionWriterQos(std::chrono::seconds(1)));
    reader_ = subscriber_->create_datareader(in_topic,
                                             canopy::dds::actionReaderQos(std::chrono::seconds(1)),
                                             this, fdds::StatusMask::data_available());
    if (!writer_ || !reader_) throw std::runtime_error("raw: no writer or reader");
  }
  ~RawLink() override {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  RawLink(const RawLink&) = delete;
  RawLink& operator=(const RawLink&) = delete;

  void on_data_available(fdds::DataReader* reader) override {
    canopy_wire::CommandSample sample;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (echo_) {
        writer_->write(&sample);
        continue;
      }
      {
        std::lock_guard lock(mutex_);
        last_ = sample.goal_id();
      }
      cv_.notify_all();
    }
  }

  /// Until this side's writer and reader both see the peer's (never a fixed delay).
  bool waitMatched(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      fdds::PublicationMatchedStatus pub;
      fdds::SubscriptionMatchedStatus sub;
      writer_->get_publication_matched_status(pub);
      reader_->get_subscription_matched_status(sub);
      if (pub.current_count > 0 && sub.current_count > 0) return true;
      std::this_thread::sleep_for(1ms);
    }
    return false;
  }

  /// Writes sample `seq` and waits for its echo; false on timeout.
  bool roundTrip(std::uint64_t seq) {
    auto sample = rawSample(seq);
    writer_->write(&sample);
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, kReplyTimeout, [&] { return last_ == seq; });
  }

  std::uint32_t payloadBytes() {
    auto sample = rawSample(0);
    return type_.get_serialized_size_provider(&sample)();
  }

 private:
  bool echo_;
  fdds::TypeSupport type_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  fdds::DataWriter* writer_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t last_ = ~std::uint64_t{0};
};

cdds::ParticipantOptions canopyOptions(std::uint32_t domain, const char* name,
                                       long coalescing_us = 2000) {
  cdds::ParticipantOptions o;
  o.domain_id = domain;
  o.name = name;
  o.status_coalescing = std::chrono::microseconds(coalescing_us);
  return o;
}

// ---------------------------------------------------------------------------------------------
// The peer process.

int runPeer(std::uint32_t domain, long coalescing_us) {
  auto raw = std::make_unique<RawLink>(domain, kPongTopic, kPingTopic, /*echo=*/true);
  cdds::DdsParticipant participant(canopyOptions(domain, "canopy_dds_bench_peer", coalescing_us));
  std::mutex act_mutex;  // guards act and retired
  auto act = participant.makeServer(kActChannel);
  cdds::TrafficCounters retired;
  auto hold = participant.makeServer(kHoldChannel);
  engine::WakeSignal wake;
  act->setWakeCallback([&] { wake.notify(); });
  hold->setWakeCallback([&] { wake.notify(); });
  std::atomic<bool> stop{false};
  std::thread serve([&] {
    using engine::ReplyKind;
    while (!stop.load()) {
      engine::GoalMessage goal;
      std::unique_lock lock(act_mutex);
      while (act->poll(goal)) {
        if (goal.kind == engine::GoalMessageKind::Cancel) {
          act->send({goal.goal_id, ReplyKind::Canceled, {}});
          continue;
        }
        act->send({goal.goal_id, ReplyKind::Accepted, {}});
        act->send({goal.goal_id, ReplyKind::Running, {}});
        act->send({goal.goal_id, ReplyKind::Succeeded, {format::Value(kTarget)}});
      }
      lock.unlock();
      while (hold->poll(goal)) {
        if (goal.kind == engine::GoalMessageKind::Cancel) {
          hold->send({goal.goal_id, ReplyKind::Canceled, {format::Value(kTarget)}});
          continue;
        }
        hold->send({goal.goal_id, ReplyKind::Accepted, {}});
        hold->send({goal.goal_id, ReplyKind::Running, {}});
      }
      wake.waitUntil(Clock::now() + 100ms);
    }
  });
  fmt::print("ready\n");
  std::fflush(stdout);
  for (std::string line; std::getline(std::cin, line);) {
    if (line == "counters") {
      std::lock_guard lock(act_mutex);
      auto a = act->sent();
      a.messages += retired.messages;
      a.bytes += retired.bytes;
      const auto h = hold->sent();
      fmt::print("counters {} {} {} {}\n", a.messages, a.bytes, h.messages, h.bytes);
    } else if (line == "reset") {
      std::lock_guard lock(act_mutex);
      const auto a = act->sent();
      retired.messages += a.messages;
      retired.bytes += a.bytes;
      act.reset();
      act = participant.makeServer(kActChannel);
      act->setWakeCallback([&] { wake.notify(); });
      fmt::print("reset\n");
    } else if (line == "sync") {
      std::lock_guard lock(act_mutex);
      fmt::print("{}\n", act->waitForClient(kMatchTimeout) ? "synced" : "no client");
    } else if (line == "raw_done") {
      raw.reset();
      fmt::print("raw_done\n");
    }
    std::fflush(stdout);
  }
  stop = true;
  wake.notify();
  serve.join();
  return 0;
}

// ---------------------------------------------------------------------------------------------
// The parent: the peer as a child with a line protocol on its stdin/stdout.

class Peer {
 public:
  Peer(std::uint32_t domain, long coalescing_us) {
    int to_child[2], from_child[2];
    if (pipe(to_child) != 0 || pipe(from_child) != 0) throw std::runtime_error("pipe failed");
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      dup2(to_child[0], STDIN_FILENO);
      dup2(from_child[1], STDOUT_FILENO);
      for (int fd : {to_child[0], to_child[1], from_child[0], from_child[1]}) close(fd);
      std::string d = std::to_string(domain);
      std::string c = std::to_string(coalescing_us);
      char self[] = "canopy_dds_bench";
      char mode[] = "peer";
      char* argv[] = {self, mode, d.data(), c.data(), nullptr};
      execv("/proc/self/exe", argv);
      _exit(127);
    }
    close(to_child[0]);
    close(from_child[1]);
    in_ = to_child[1];
    out_ = from_child[0];
  }
  ~Peer() {
    if (in_ >= 0) close(in_);
    if (pid_ > 0) {
      // Closing stdin ends the peer; do not wait for ever.
      for (int i = 0; i < 300; ++i) {
        if (waitpid(pid_, nullptr, WNOHANG) == pid_) {
          pid_ = -1;
          break;
        }
        std::this_thread::sleep_for(10ms);
      }
      if (pid_ > 0) {
        kill(pid_, SIGKILL);
        waitpid(pid_, nullptr, 0);
      }
    }
    close(out_);
  }
  Peer(const Peer&) = delete;
  Peer& operator=(const Peer&) = delete;

  void send(const std::string& line) {
    const std::string l = line + "\n";
    if (write(in_, l.data(), l.size()) != static_cast<ssize_t>(l.size())) {
      throw std::runtime_error("peer: write failed");
    }
  }
  /// The next line the peer prints; throws after `timeout`.
  std::string readLine(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      if (const auto pos = buffer_.find('\n'); pos != std::string::npos) {
        std::string line = buffer_.substr(0, pos);
        buffer_.erase(0, pos + 1);
        return line;
      }
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      pollfd p{out_, POLLIN, 0};
      if (left.count() <= 0 || ::poll(&p, 1, static_cast<int>(left.count())) <= 0) {
        throw std::runtime_error("peer: no answer in time");
      }
      char chunk[256];
      const ssize_t n = read(out_, chunk, sizeof chunk);
      if (n <= 0) throw std::runtime_error("peer: exited");
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }
  void expect(const std::string& line, std::chrono::milliseconds timeout) {
    const std::string got = readLine(timeout);
    if (got != line) throw std::runtime_error(fmt::format("peer: '{}', not '{}'", got, line));
  }
  struct ServerCounters {
    cdds::TrafficCounters act, hold;
  };
  ServerCounters counters() {
    send("counters");
    std::istringstream in(readLine(5s));
    std::string word;
    ServerCounters c;
    in >> word >> c.act.messages >> c.act.bytes >> c.hold.messages >> c.hold.bytes;
    if (word != "counters" || !in) throw std::runtime_error("peer: bad counters line");
    return c;
  }

 private:
  pid_t pid_ = -1;
  int in_ = -1, out_ = -1;
  std::string buffer_;
};

struct Stats {
  double median, p90, p99, min, max, mean;
};

Stats stats(std::vector<double> us) {
  std::sort(us.begin(), us.end());
  auto rank = [&](double q) {
    // Nearest rank.
    auto i = static_cast<std::size_t>(q * static_cast<double>(us.size()) + 0.999999);
    return us[std::clamp<std::size_t>(i, 1, us.size()) - 1];
  };
  double sum = 0;
  for (double v : us) sum += v;
  return {rank(0.5),  rank(0.9), rank(0.99),
          us.front(), us.back(), sum / static_cast<double>(us.size())};
}

double microseconds(Clock::duration d) {
  return std::chrono::duration<double, std::micro>(d).count();
}

/// UDP datagrams sent in this network namespace so far (/proc/net/snmp, "Udp: ... OutDatagrams").
std::uint64_t udpOutDatagrams() {
  std::ifstream in("/proc/net/snmp");
  std::string header, values;
  while (std::getline(in, header)) {
    if (header.rfind("Udp:", 0) != 0 || !std::getline(in, values)) continue;
    std::istringstream h(header), v(values);
    for (std::string name, value; h >> name && v >> value;) {
      if (name == "OutDatagrams") return std::stoull(value);
    }
  }
  return 0;
}

/// Waits for the reply of `kind` to goal `id` on `client`; counts the replies of that goal seen.
struct Seen {
  int accepted = 0, running = 0;
};
void awaitReply(cdds::DdsActionClient& client, engine::WakeSignal& wake, std::uint64_t id,
                engine::ReplyKind want, Seen& seen) {
  const auto deadline = Clock::now() + kReplyTimeout;
  for (;;) {
    engine::ReplyMessage reply;
    while (client.poll(reply)) {
      if (reply.goal_id != id) continue;
      if (reply.kind == want) return;
      if (reply.kind == engine::ReplyKind::Accepted) {
        ++seen.accepted;
      } else if (reply.kind == engine::ReplyKind::Running) {
        ++seen.running;
      } else {
        throw std::runtime_error(
            fmt::format("goal {} ended with reply kind {}", id, static_cast<int>(reply.kind)));
      }
    }
    if (Clock::now() >= deadline) throw std::runtime_error(fmt::format("goal {}: no reply", id));
    wake.waitUntil(deadline);
  }
}

struct Options {
  std::uint32_t domain = 200;
  int n = 2000;
  int warmup = 200;
  /// A new DdsActionClient/DdsActionServer pair on /bench/act every this many goals: the
  /// endpoints stop delivering after about 10 goals (Fast DDS's default max_instances, see
  /// docs/performance.md). 0: one pair for the whole run.
  int goals_per_pair = 0;
  double seconds = 2.0;
  /// The peer's ParticipantOptions::status_coalescing, µs (0: every status written at once).
  long coalescing_us = 2000;
  /// Pause before each timed round trip, raw or action, µs: longer than the coalescing window,
  /// so that no round trip overlaps the previous action's held writes.
  long gap_us = 3000;
};

int runBench(const Options& o) {
  const auto start = Clock::now();
  Peer peer(o.domain, o.coalescing_us);

  // 1. Raw ping-pong.
  auto raw = std::make_unique<RawLink>(o.domain, kPingTopic, kPongTopic, /*echo=*/false);
  peer.expect("ready", kMatchTimeout);
  if (!raw->waitMatched(kMatchTimeout)) throw std::runtime_error("raw: peer never matched");
  const std::uint32_t raw_bytes = raw->payloadBytes();
  // 2. Action round trip.
  cdds::DdsParticipant participant(canopyOptions(o.domain, "canopy_dds_bench"));
  auto act = participant.makeClient(kActChannel);
  auto hold = participant.makeClient(kHoldChannel);
  engine::WakeSignal wake;
  act->setWakeCallback([&] { wake.notify(); });
  hold->setWakeCallback([&] { wake.notify(); });
  if (!act->waitForServer(kMatchTimeout) || !hold->waitForServer(kMatchTimeout)) {
    throw std::runtime_error("action: server never matched");
  }
  // Raw and action round trips alternate (which one goes first alternates too), so that both
  // see the same machine load: on a shared 2-core machine the load drifts within seconds.
  std::vector<double> raw_us;
  raw_us.reserve(static_cast<std::size_t>(o.n));
  std::uint64_t raw_seq = 0;
  auto raw_round_trip = [&](bool keep) {
    const auto t0 = Clock::now();
    if (!raw->roundTrip(raw_seq)) {
      throw std::runtime_error(fmt::format("raw: round trip {} timed out", raw_seq));
    }
    ++raw_seq;
    if (keep) raw_us.push_back(microseconds(Clock::now() - t0));
  };
  std::vector<double> act_us;
  act_us.reserve(static_cast<std::size_t>(o.n));
  std::vector<double> act_later_us;  // without the first goal of each endpoint pair
  Seen seen;
  cdds::TrafficCounters client0;
  Peer::ServerCounters server0;
  std::uint64_t id = 1;
  cdds::TrafficCounters retired;  // counters of clients replaced by goals_per_pair
  for (int i = 0; i < o.warmup + o.n; ++i, ++id) {
    if (o.goals_per_pair > 0 && i > 0 && i % o.goals_per_pair == 0) {
      const auto c = act->sent();
      retired.messages += c.messages;
      retired.bytes += c.bytes;
      act.reset();
      peer.send("reset");
      peer.expect("reset", 5s);
      act = participant.makeClient(kActChannel);
      act->setWakeCallback([&] { wake.notify(); });
      if (!act->waitForServer(kMatchTimeout)) throw std::runtime_error("action: no rematch");
      // Both sides matched: the client may still have seen the old server go, not the new one.
      peer.send("sync");
      peer.expect("synced", kMatchTimeout + 1s);
    }
    if (i == o.warmup) {
      client0 = act->sent();
      client0.messages += retired.messages;
      client0.bytes += retired.bytes;
      server0 = peer.counters();
      seen = {};
      wake.consume();
    }
    // Every timed round trip, raw or action, starts after the same pause: the server writes
    // its held samples (state, unregistrations) after the coalescing window, off the action's
    // path, and the pause keeps them out of the next measurement. Pausing before the raw one
    // too keeps the two alike: both start with idle cores and sleeping threads.
    const auto pause = [&] { std::this_thread::sleep_for(std::chrono::microseconds(o.gap_us)); };
    if (i % 2 == 0) {
      pause();
      raw_round_trip(i >= o.warmup);
    }
    pause();
    const auto t0 = Clock::now();
    act->send({id, engine::GoalMessageKind::Goal, {format::Value(kTarget)}});
    awaitReply(*act, wake, id, engine::ReplyKind::Succeeded, seen);
    const auto took = Clock::now() - t0;
    if (i % 2 == 1) {
      pause();
      raw_round_trip(i >= o.warmup);
    }
    if (i < o.warmup) continue;
    act_us.push_back(microseconds(took));
    if (o.goals_per_pair <= 0 || i % o.goals_per_pair != 0) act_later_us.push_back(act_us.back());
  }
  auto client1 = act->sent();
  client1.messages += retired.messages;
  client1.bytes += retired.bytes;
  const auto server1 = peer.counters();
  raw.reset();
  peer.send("raw_done");
  peer.expect("raw_done", 5s);

  // 3. Traffic per second, idle and with a goal RUNNING that does not finish.
  auto window = [&](cdds::TrafficCounters& client_msgs, Peer::ServerCounters& server_msgs,
                    std::uint64_t& udp, double& secs) {
    const auto c0 = hold->sent();
    const auto a0 = act->sent();
    const auto s0 = peer.counters();
    const auto u0 = udpOutDatagrams();
    const auto t0 = Clock::now();
    std::this_thread::sleep_for(std::chrono::duration<double>(o.seconds));
    const auto c1 = hold->sent();
    const auto a1 = act->sent();
    const auto s1 = peer.counters();
    udp = udpOutDatagrams() - u0;
    secs = std::chrono::duration<double>(Clock::now() - t0).count();
    client_msgs.messages = (c1.messages - c0.messages) + (a1.messages - a0.messages);
    client_msgs.bytes = (c1.bytes - c0.bytes) + (a1.bytes - a0.bytes);
    server_msgs.act.messages = s1.act.messages - s0.act.messages;
    server_msgs.hold.messages = s1.hold.messages - s0.hold.messages;
  };
  cdds::TrafficCounters idle_client, run_client;
  Peer::ServerCounters idle_server, run_server;
  std::uint64_t idle_udp = 0, run_udp = 0;
  double idle_s = 0, run_s = 0;
  window(idle_client, idle_server, idle_udp, idle_s);

  const std::uint64_t held = 1'000'000;
  Seen hold_seen;
  hold->send({held, engine::GoalMessageKind::Goal, {format::Value(kTarget)}});
  awaitReply(*hold, wake, held, engine::ReplyKind::Running, hold_seen);
  window(run_client, run_server, run_udp, run_s);
  hold->send({held, engine::GoalMessageKind::Cancel, {}});
  awaitReply(*hold, wake, held, engine::ReplyKind::Canceled, hold_seen);

  // Report.
  const auto r = stats(raw_us);
  const auto a = stats(act_us);
  const auto al = stats(act_later_us.empty() ? act_us : act_later_us);
  const double n = o.n;
  const double client_msgs = static_cast<double>(client1.messages - client0.messages) / n;
  const double client_bytes = static_cast<double>(client1.bytes - client0.bytes) / n;
  const double server_msgs = static_cast<double>(server1.act.messages - server0.act.messages) / n;
  const double server_bytes = static_cast<double>(server1.act.bytes - server0.act.bytes) / n;

  fmt::print("canopy_dds_bench: domain {}, UDPv4 loopback, {} round trips after {} warm-up\n",
             o.domain, o.n, o.warmup);
  fmt::print("payload: CommandSample with one Pose2D, {} B serialized (raw and action command)\n\n",
             raw_bytes);
  fmt::print(
      "| round trip (µs)             | median | p90    | p99    | min    | max     | mean   |\n");
  fmt::print(
      "|-----------------------------|--------|--------|--------|--------|---------|--------|\n");
  auto row = [](const char* what, const Stats& s) {
    fmt::print("| {:<27} | {:>6.1f} | {:>6.1f} | {:>6.1f} | {:>6.1f} | {:>7.1f} | {:>6.1f} |\n",
               what, s.median, s.p90, s.p99, s.min, s.max, s.mean);
  };
  row("raw Fast DDS ping-pong", r);
  row("canopy action, to SUCCEEDED", a);
  row("  same, not 1st of a pair", al);
  fmt::print("| {:<27} | {:>5.2f}× | {:>5.2f}× | {:>5.2f}× |        |         | {:>5.2f}× |\n\n",
             "ratio action / raw", a.median / r.median, a.p90 / r.p90, a.p99 / r.p99,
             a.mean / r.mean);
  fmt::print(
      "(a new client/server pair every {} goals, 0: never; server status coalescing {} µs; "
      "{} µs pause before each timed round trip)\n",
      o.goals_per_pair, o.coalescing_us, o.gap_us);
  fmt::print("per action: client {:.2f} messages / {:.1f} B, server {:.2f} messages / {:.1f} B\n",
             client_msgs, client_bytes, server_msgs, server_bytes);
  fmt::print("            total {:.2f} messages / {:.1f} B (payload, without RTPS headers)\n",
             client_msgs + server_msgs, client_bytes + server_bytes);
  fmt::print("            replies seen before SUCCEEDED: ACCEPTED {:.1f}%, RUNNING {:.1f}%\n",
             100.0 * seen.accepted / n, 100.0 * seen.running / n);
  fmt::print("\n| window ({:.1f} s)               | endpoint msgs/s | UDP datagrams/s (netns) |\n",
             o.seconds);
  fmt::print("|------------------------------|-----------------|-------------------------|\n");
  auto traffic = [](const char* what, const cdds::TrafficCounters& c, const Peer::ServerCounters& s,
                    std::uint64_t udp, double secs) {
    const double msgs = static_cast<double>(c.messages + s.act.messages + s.hold.messages);
    fmt::print("| {:<28} | {:>15.2f} | {:>23.1f} |\n", what, msgs / secs,
               static_cast<double>(udp) / secs);
  };
  traffic("idle (no goal)", idle_client, idle_server, idle_udp, idle_s);
  traffic("one goal RUNNING, unfinished", run_client, run_server, run_udp, run_s);
  fmt::print("\ntotal wall time {:.1f} s\n",
             std::chrono::duration<double>(Clock::now() - start).count());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc == 4 && std::string(argv[1]) == "peer") {
      return runPeer(static_cast<std::uint32_t>(std::stoul(argv[2])), std::stol(argv[3]));
    }
    Options o;
    for (int i = 1; i + 1 < argc; i += 2) {
      const std::string flag = argv[i];
      const std::string value = argv[i + 1];
      if (flag == "--domain") {
        o.domain = static_cast<std::uint32_t>(std::stoul(value));
      } else if (flag == "--n") {
        o.n = std::stoi(value);
      } else if (flag == "--warmup") {
        o.warmup = std::stoi(value);
      } else if (flag == "--goals-per-pair") {
        o.goals_per_pair = std::stoi(value);
      } else if (flag == "--seconds") {
        o.seconds = std::stod(value);
      } else if (flag == "--coalesce-us") {
        o.coalescing_us = std::stol(value);
      } else if (flag == "--gap-us") {
        o.gap_us = std::stol(value);
      } else {
        throw std::invalid_argument("unknown flag " + flag);
      }
    }
    if (argc % 2 == 0) throw std::invalid_argument("flags take one value each");
    if (o.domain > 232) throw std::invalid_argument("domain id must be 0..232");
    if (o.n < 1 || o.warmup < 0 || o.seconds <= 0) throw std::invalid_argument("bad count");
    return runBench(o);
  } catch (const std::exception& e) {
    fmt::print(stderr, "canopy_dds_bench: {}\n", e.what());
    fmt::print(stderr,
               "usage: canopy_dds_bench [--domain D] [--n N] [--warmup W] [--seconds S]"
               " [--goals-per-pair K] [--coalesce-us US] [--gap-us US]\n");
    return 1;
  }
}
