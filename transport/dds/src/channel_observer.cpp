#include "canopy/dds/channel_observer.h"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <mutex>
#include <stdexcept>

#include "canopy/dds/qos.h"
#include "canopy/format/channel_names.h"
#include "canopy_actionPubSubTypes.h"
#include "wire_values.h"

namespace canopy::dds {

namespace fdds = eprosima::fastdds::dds;

std::string channelSampleKind(const ChannelSample& sample) {
  static constexpr const char* kCommands[] = {"START", "CANCEL"};
  static constexpr const char* kStatuses[] = {"ACCEPTED", "REJECTED", "RUNNING", "SUCCEEDED",
                                              "FAILED",   "CANCELED", "SKIPPED"};
  switch (sample.topic) {
    case ChannelSample::Topic::Command:
      return sample.kind < 2 ? kCommands[sample.kind] : "UNKNOWN";
    case ChannelSample::Topic::Status:
      return sample.kind < 7 ? kStatuses[sample.kind] : "UNKNOWN";
    case ChannelSample::Topic::State:
      break;
  }
  return {};
}

namespace {

fdds::DataReaderQos observerQos() {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  // Best-effort: the endpoints' reliable writers then keep nothing for the observer and wait
  // for no acknowledgement from it, so a stalled monitor cannot slow a channel.
  q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 1;
  q.resource_limits().max_instances = fdds::LENGTH_UNLIMITED;
  q.resource_limits().max_samples = fdds::LENGTH_UNLIMITED;
  q.resource_limits().max_samples_per_instance = 1;
  return q;
}

}  // namespace

struct ChannelObserver::Impl {
  /// One topic's reader; the listener turns its samples into ChannelSamples.
  struct Reader final : fdds::DataReaderListener {
    Impl* owner = nullptr;
    std::string channel;
    ChannelSample::Topic which = ChannelSample::Topic::Command;
    fdds::Topic* topic = nullptr;
    fdds::DataReader* reader = nullptr;

    void on_data_available(fdds::DataReader* r) override {
      switch (which) {
        case ChannelSample::Topic::Command:
          return drain<canopy_wire::CommandSample>(r);
        case ChannelSample::Topic::State:
          return drain<canopy_wire::StateSample>(r);
        case ChannelSample::Topic::Status:
          return drain<canopy_wire::StatusSample>(r);
      }
    }

    template <class Wire>
    void drain(fdds::DataReader* r) {
      Wire wire;
      fdds::SampleInfo info;
      while (r->take_next_sample(&wire, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        ChannelSample s;
        s.channel = channel;
        s.topic = which;
        s.goal_id = wire.goal_id();
        s.bundle_digest = wire.bundle_digest();
        if constexpr (std::is_same_v<Wire, canopy_wire::CommandSample>) {
          s.kind = wire.kind();
          detail::fromWire(wire.inputs(), s.values, s.malformed);
        } else if constexpr (std::is_same_v<Wire, canopy_wire::StatusSample>) {
          s.kind = wire.status();
          detail::fromWire(wire.state(), s.values, s.malformed);
        } else {
          detail::fromWire(wire.values(), s.values, s.malformed);
        }
        std::lock_guard lock(owner->mutex);
        if (owner->callback) owner->callback(s);
      }
    }
  };

  fdds::DomainParticipant* participant = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  fdds::TypeSupport command_type = sizedToSamples(new canopy_wire::CommandSamplePubSubType());
  fdds::TypeSupport status_type = sizedToSamples(new canopy_wire::StatusSamplePubSubType());
  fdds::TypeSupport state_type = sizedToSamples(new canopy_wire::StateSamplePubSubType());
  std::vector<std::unique_ptr<Reader>> readers;
  std::mutex mutex;
  Callback callback;

  Impl(DdsParticipant& p, const std::vector<std::string>& channels, Callback cb)
      : participant(p.native()), callback(std::move(cb)) {
    command_type.register_type(participant);
    status_type.register_type(participant);
    state_type.register_type(participant);
    fdds::SubscriberQos sub = fdds::SUBSCRIBER_QOS_DEFAULT;
    if (!p.options().partition.empty()) sub.partition().push_back(p.options().partition.c_str());
    subscriber = participant->create_subscriber(sub);
    if (!subscriber) throw std::runtime_error("Fast DDS refused a channel observer's subscriber");
    try {
      for (const std::string& channel : channels) {
        const format::ChannelTopics topics = format::channelTopics(channel);
        add(channel, ChannelSample::Topic::Command, topics.command, command_type);
        add(channel, ChannelSample::Topic::State, topics.state, state_type);
        add(channel, ChannelSample::Topic::Status, topics.status, status_type);
      }
    } catch (...) {
      close();
      throw;
    }
  }
  ~Impl() { close(); }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  void add(const std::string& channel, ChannelSample::Topic which, const std::string& name,
           fdds::TypeSupport& type) {
    auto r = std::make_unique<Reader>();
    r->owner = this;
    r->channel = channel;
    r->which = which;
    r->topic = participant->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (!r->topic) throw std::runtime_error("Fast DDS refused the topic " + name);
    Reader* raw = r.get();
    readers.push_back(std::move(r));
    raw->reader = subscriber->create_datareader(raw->topic, observerQos(), raw,
                                                fdds::StatusMask::data_available());
    if (!raw->reader) throw std::runtime_error("Fast DDS refused a reader of " + name);
  }

  void close() {
    for (auto& r : readers) {
      if (r->reader) {
        r->reader->set_listener(nullptr);
        subscriber->delete_datareader(r->reader);
      }
    }
    for (auto& r : readers) {
      if (r->topic) participant->delete_topic(r->topic);
    }
    readers.clear();
    if (subscriber) participant->delete_subscriber(subscriber);
    subscriber = nullptr;
  }
};

ChannelObserver::ChannelObserver(DdsParticipant& participant,
                                 const std::vector<std::string>& channels, Callback on_sample)
    : impl_(std::make_unique<Impl>(participant, channels, std::move(on_sample))) {}
ChannelObserver::~ChannelObserver() = default;

int ChannelObserver::matchedWriters() const {
  int n = 0;
  for (const auto& r : impl_->readers) {
    fdds::SubscriptionMatchedStatus status;
    r->reader->get_subscription_matched_status(status);
    n += status.current_count;
  }
  return n;
}

}  // namespace canopy::dds
