#include "canopy/dds/presence.h"

#include <fmt/format.h>
#include <pthread.h>
#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <map>
#include <mutex>
#include <random>
#include <stdexcept>
#include <thread>

#include "canopy/dds/participant.h"
#include "canopy/dds/qos.h"
#include "canopy_presencePubSubTypes.h"

namespace canopy::dds {

namespace fdds = eprosima::fastdds::dds;

namespace {

/// Which presence topics an agent writes and reads. Each agent writes on its role's topic and
/// reads the other role's — a planner hears every robot, a robot hears the planner, and robots
/// never hear each other, so beats cost O(robots), not O(robots²) — and it writes and reads the
/// topic of its own host name, where a second agent for the same host shows up.
struct PresenceTopics {
  std::string write_role;
  std::string read_role;
  std::string host;
};

PresenceTopics presenceTopics(const PresenceInfo& self) {
  const bool planner = self.kind == "planner";
  return {planner ? "canopy/presence/planners" : "canopy/presence/robots",
          planner ? "canopy/presence/robots" : "canopy/presence/planners",
          "canopy/presence/host/" + self.host};
}

PresenceInfo fromWire(const canopy_wire::PresenceSample& s) {
  PresenceInfo info;
  info.host = s.host();
  info.kind = s.kind();
  info.robot_type = s.robot_type();
  info.digest = s.digest();
  for (const auto& source : s.sources()) info.sources.push_back({source.path(), source.sha256()});
  info.instance = s.instance();
  info.start_time = s.start_time();
  info.pid = s.pid();
  return info;
}

canopy_wire::PresenceSample toWire(const PresenceInfo& info) {
  canopy_wire::PresenceSample s;
  s.host(info.host);
  s.kind(info.kind);
  s.robot_type(info.robot_type);
  s.digest(info.digest);
  for (const auto& source : info.sources) {
    canopy_wire::SourceHash h;
    h.path(source.path);
    h.sha256(source.sha256);
    s.sources().push_back(h);
  }
  s.instance(info.instance);
  s.start_time(info.start_time);
  s.pid(info.pid);
  return s;
}

}  // namespace

/// Tracks every presence writer by its publication handle: an agent is alive while its beats
/// arrive, and gone when none came for a lease or its writer is unmatched (a clean exit).
///
/// The beats are samples, not DDS liveliness: with AUTOMATIC liveliness Fast DDS 2.9 takes any
/// live writer of a reader's remote peers as proof that all of them are alive
/// (eProsima/Fast-DDS#4373, fixed in 2.10+), so with two robots a killed one was not reported
/// lost before the participant lease (20 s) ran out.
struct Presence::Impl final : fdds::DataReaderListener {
  struct Peer {
    PresenceInfo info;
    bool alive = false;
    std::chrono::steady_clock::time_point heard;
  };

  std::uint64_t self_instance = 0;
  Handler handler;
  fdds::DomainParticipant* participant = nullptr;
  fdds::TypeSupport type = sizedToSamples(new canopy_wire::PresenceSamplePubSubType());
  fdds::Publisher* publisher = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  std::vector<fdds::DataWriter*> writers;  ///< Role topic, host topic.
  std::vector<fdds::DataReader*> readers;  ///< The other role's topic, host topic.
  std::chrono::milliseconds lease{1000};
  canopy_wire::PresenceSample sample;  ///< This agent's, written again on every beat.

  mutable std::mutex mutex;
  /// By writer: one agent is heard on up to two topics (its role's and its host's).
  std::map<fdds::InstanceHandle_t, Peer> peers;  // guarded by mutex

  /// Whether another writer than `except` of agent `instance` is alive. Events are per agent:
  /// Joined when its first writer is heard, Left when its last one goes. Needs `mutex`.
  bool heardElsewhere(std::uint64_t instance, const fdds::InstanceHandle_t& except) const {
    for (const auto& [handle, peer] : peers) {
      if (handle != except && peer.alive && peer.info.instance == instance) return true;
    }
    return false;
  }

  std::thread heartbeat;
  std::mutex heartbeat_mutex;
  std::condition_variable heartbeat_stop;
  bool stopping = false;  // guarded by heartbeat_mutex
  bool silent = false;    // guarded by heartbeat_mutex

  /// Every quarter lease until stopped: announces this agent again, and reports every peer not
  /// heard from for a lease as gone.
  void beat() {
    std::unique_lock lock(heartbeat_mutex);
    while (!heartbeat_stop.wait_for(lock, lease / 4, [&] { return stopping; })) {
      if (silent) continue;
      for (auto* writer : writers) writer->write(&sample);
      expire();
    }
  }

  void expire() {
    std::vector<PresenceEvent> events;
    {
      std::lock_guard peers_lock(mutex);
      const auto now = std::chrono::steady_clock::now();
      for (auto& [handle, peer] : peers) {
        if (peer.alive && now - peer.heard > lease) {
          peer.alive = false;
          if (!heardElsewhere(peer.info.instance, handle)) {
            events.push_back({PresenceEvent::Kind::Left, peer.info});
          }
        }
      }
    }
    deliver(events);
  }

  void on_data_available(fdds::DataReader* r) override {
    // Take first, then lock: Fast DDS holds the reader's own lock while it calls listeners.
    std::vector<std::pair<fdds::InstanceHandle_t, canopy_wire::PresenceSample>> arrived;
    canopy_wire::PresenceSample sample_in;
    fdds::SampleInfo info;
    while (r->take_next_sample(&sample_in, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data && sample_in.instance() != self_instance) {
        arrived.emplace_back(info.publication_handle, sample_in);
      }
    }
    std::vector<PresenceEvent> events;
    {
      std::lock_guard lock(mutex);
      for (const auto& [handle, s] : arrived) {
        Peer& peer = peers[handle];
        peer.heard = std::chrono::steady_clock::now();
        if (peer.alive) continue;
        peer.info = fromWire(s);
        peer.alive = true;
        if (!heardElsewhere(peer.info.instance, handle)) {
          events.push_back({PresenceEvent::Kind::Joined, peer.info});
        }
      }
    }
    deliver(events);
  }

  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& status) override {
    if (status.current_count_change >= 0) return;
    std::vector<PresenceEvent> events;
    {
      std::lock_guard lock(mutex);
      const auto it = peers.find(status.last_publication_handle);
      if (it == peers.end()) return;
      if (it->second.alive && !heardElsewhere(it->second.info.instance, it->first)) {
        events.push_back({PresenceEvent::Kind::Left, it->second.info});
      }
      peers.erase(it);
    }
    deliver(events);
  }

  void deliver(const std::vector<PresenceEvent>& events) {
    for (const auto& e : events) handler(e);
  }
};

Presence::Presence(DdsParticipant& participant, const std::string& partition, PresenceInfo self,
                   Handler handler)
    : self_(std::move(self)), impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.self_instance = self_.instance;
  d.handler = std::move(handler);
  d.participant = participant.native();
  d.type.register_type(d.participant);
  fdds::PublisherQos pub = fdds::PUBLISHER_QOS_DEFAULT;
  fdds::SubscriberQos sub = fdds::SUBSCRIBER_QOS_DEFAULT;
  if (!partition.empty()) {
    pub.partition().push_back(partition.c_str());
    sub.partition().push_back(partition.c_str());
  }
  d.publisher = d.participant->create_publisher(pub);
  d.subscriber = d.participant->create_subscriber(sub);
  if (!d.publisher || !d.subscriber) {
    throw std::runtime_error("presence: Fast DDS refused a publisher or subscriber");
  }
  const auto lease = participant.options().liveliness_lease;
  d.lease = lease;
  const PresenceTopics names = presenceTopics(self_);
  // Several robots of one process share the participant and so the role topics: each finds
  // the topic another made, and the participant deletes them with itself.
  auto topic = [&](const std::string& name) {
    if (auto* found = d.participant->lookup_topicdescription(name)) {
      return static_cast<fdds::Topic*>(found);
    }
    auto* t = d.participant->create_topic(name, d.type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (!t) throw std::runtime_error(fmt::format("presence: Fast DDS refused topic {}", name));
    return t;
  };
  fdds::Topic* write_role = topic(names.write_role);
  fdds::Topic* read_role = topic(names.read_role);
  fdds::Topic* host = topic(names.host);
  for (auto* t : {read_role, host}) {
    auto* r =
        d.subscriber->create_datareader(t, actionReaderQos(lease), &d, fdds::StatusMask::all());
    if (!r) throw std::runtime_error("presence: Fast DDS refused a reader");
    d.readers.push_back(r);
  }
  d.sample = toWire(self_);
  for (auto* t : {write_role, host}) {
    auto* w = d.publisher->create_datawriter(t, presenceWriterQos(lease));
    if (!w) throw std::runtime_error("presence: Fast DDS refused a writer");
    d.writers.push_back(w);
    if (!w->write(&d.sample)) {
      throw std::runtime_error("presence: the announcement could not be written");
    }
  }
  d.heartbeat = std::thread([&d] {
    pthread_setname_np(pthread_self(), "canopy-presence");
    d.beat();
  });
}

Presence::~Presence() {
  Impl& d = *impl_;
  {
    std::lock_guard lock(d.heartbeat_mutex);
    d.stopping = true;
  }
  d.heartbeat_stop.notify_all();
  d.heartbeat.join();
  for (auto* r : d.readers) r->set_listener(nullptr);
  for (auto* w : d.writers) d.publisher->delete_datawriter(w);
  for (auto* r : d.readers) d.subscriber->delete_datareader(r);
  d.participant->delete_publisher(d.publisher);
  d.participant->delete_subscriber(d.subscriber);
}

void Presence::silence() {
  std::lock_guard lock(impl_->heartbeat_mutex);
  impl_->silent = true;
}

void Presence::lingerUntilHeard(std::chrono::milliseconds timeout) {
  fdds::DataWriter* role = impl_->writers.front();
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  fdds::PublicationMatchedStatus matched;
  while (role->get_publication_matched_status(matched) == ReturnCode_t::RETCODE_OK &&
         matched.current_count == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const auto left = std::chrono::duration<double>(deadline - std::chrono::steady_clock::now());
  if (left.count() > 0)
    role->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(left.count()));
}

std::vector<PresenceInfo> Presence::live() const {
  std::lock_guard lock(impl_->mutex);
  std::vector<PresenceInfo> out;
  for (const auto& entry : impl_->peers) {
    const auto& peer = entry.second;  // a named reference: clang 14 cannot capture a binding
    const bool listed = std::any_of(out.begin(), out.end(), [&](const PresenceInfo& p) {
      return p.instance == peer.info.instance;
    });
    if (peer.alive && !listed) out.push_back(peer.info);
  }
  return out;
}

std::uint64_t newInstanceId() {
  std::random_device device;
  std::uint64_t id = 0;
  while (id == 0) {
    id = (std::uint64_t{device()} << 32) ^ device() ^ static_cast<std::uint64_t>(getpid());
  }
  return id;
}

}  // namespace canopy::dds
