#include "canopy/dds/presence.h"

#include <fmt/format.h>
#include <unistd.h>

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

#include "canopy/dds/participant.h"
#include "canopy/dds/qos.h"
#include "canopy_presencePubSubTypes.h"

namespace canopy::dds {

namespace fdds = eprosima::fastdds::dds;

namespace {

constexpr const char* kPresenceTopic = "canopy/presence";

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

/// Tracks every presence writer by its publication handle: an agent is alive while its writer
/// asserts liveliness, and gone when the lease expires or the writer is unmatched.
struct Presence::Impl final : fdds::DataReaderListener {
  struct Peer {
    PresenceInfo info;
    bool alive = false;
  };

  std::uint64_t self_instance = 0;
  Handler handler;
  fdds::DomainParticipant* participant = nullptr;
  fdds::TypeSupport type{new canopy_wire::PresenceSamplePubSubType()};
  fdds::Publisher* publisher = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  fdds::Topic* topic = nullptr;
  fdds::DataWriter* writer = nullptr;
  fdds::DataReader* reader = nullptr;

  mutable std::mutex mutex;
  std::map<fdds::InstanceHandle_t, Peer> peers;

  void on_data_available(fdds::DataReader* r) override {
    std::vector<PresenceEvent> events;
    canopy_wire::PresenceSample sample;
    fdds::SampleInfo info;
    {
      std::lock_guard lock(mutex);
      while (r->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
        if (info.valid_data && sample.instance() != self_instance) {
          Peer& peer = peers[info.publication_handle];
          const bool was_alive = peer.alive;
          peer.info = fromWire(sample);
          peer.alive = true;
          if (!was_alive) events.push_back({PresenceEvent::Kind::Joined, peer.info});
        }
      }
    }
    deliver(events);
  }

  void on_liveliness_changed(fdds::DataReader*,
                             const fdds::LivelinessChangedStatus& status) override {
    if (status.alive_count_change > 0) {
      setAlive(status.last_publication_handle, true);
    } else if (status.alive_count_change < 0 || status.not_alive_count_change > 0) {
      setAlive(status.last_publication_handle, false);
    }
  }

  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& status) override {
    if (status.current_count_change < 0) {
      setAlive(status.last_publication_handle, false);
      std::lock_guard lock(mutex);
      peers.erase(status.last_publication_handle);
    }
  }

  /// A writer whose sample arrived already came back or went away.
  void setAlive(const fdds::InstanceHandle_t& handle, bool alive) {
    std::vector<PresenceEvent> events;
    {
      std::lock_guard lock(mutex);
      auto it = peers.find(handle);
      if (it == peers.end() || it->second.alive == alive) return;
      it->second.alive = alive;
      events.push_back(
          {alive ? PresenceEvent::Kind::Joined : PresenceEvent::Kind::Left, it->second.info});
    }
    deliver(events);
  }

  void deliver(const std::vector<PresenceEvent>& events) {
    for (const auto& e : events) handler(e);
  }
};

Presence::Presence(DdsParticipant& participant, PresenceInfo self, Handler handler)
    : self_(std::move(self)), impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.self_instance = self_.instance;
  d.handler = std::move(handler);
  // The agent's one DomainParticipant, found by its domain: DdsParticipant keeps its Fast DDS
  // entities to itself, and presence needs only the participant.
  d.participant = fdds::DomainParticipantFactory::get_instance()->lookup_participant(
      participant.options().domain_id);
  if (!d.participant) throw std::runtime_error("presence: no DDS participant on the domain");
  d.type.register_type(d.participant);
  fdds::PublisherQos pub = fdds::PUBLISHER_QOS_DEFAULT;
  fdds::SubscriberQos sub = fdds::SUBSCRIBER_QOS_DEFAULT;
  if (!participant.options().partition.empty()) {
    pub.partition().push_back(participant.options().partition.c_str());
    sub.partition().push_back(participant.options().partition.c_str());
  }
  d.publisher = d.participant->create_publisher(pub);
  d.subscriber = d.participant->create_subscriber(sub);
  d.topic =
      d.participant->create_topic(kPresenceTopic, d.type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (!d.publisher || !d.subscriber || !d.topic) {
    throw std::runtime_error("presence: Fast DDS refused the presence topic");
  }
  const auto lease = participant.options().liveliness_lease;
  d.reader =
      d.subscriber->create_datareader(d.topic, actionReaderQos(lease), &d, fdds::StatusMask::all());
  d.writer = d.publisher->create_datawriter(d.topic, actionWriterQos(lease));
  if (!d.reader || !d.writer) throw std::runtime_error("presence: Fast DDS refused an endpoint");
  auto sample = toWire(self_);
  if (!d.writer->write(&sample)) {
    throw std::runtime_error("presence: the announcement could not be written");
  }
}

Presence::~Presence() {
  Impl& d = *impl_;
  d.reader->set_listener(nullptr);
  d.publisher->delete_datawriter(d.writer);
  d.subscriber->delete_datareader(d.reader);
  d.participant->delete_publisher(d.publisher);
  d.participant->delete_subscriber(d.subscriber);
  d.participant->delete_topic(d.topic);
}

std::vector<PresenceInfo> Presence::live() const {
  std::lock_guard lock(impl_->mutex);
  std::vector<PresenceInfo> out;
  for (const auto& [handle, peer] : impl_->peers) {
    if (peer.alive) out.push_back(peer.info);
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
