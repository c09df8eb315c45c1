#include "canopy/dds/tree_telemetry.h"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <mutex>
#include <stdexcept>

#include "canopy/dds/qos.h"
#include "canopy/format/channel_names.h"
#include "canopy_treePubSubTypes.h"

namespace canopy::dds {

namespace fdds = eprosima::fastdds::dds;

namespace {

constexpr const char* kTypeName = "canopy_tree::TreeStatus";
constexpr std::int32_t kDepth = 2;

/// The topic on one participant, made by whichever of a writer and a reader comes first there.
class TreeTopic {
 public:
  explicit TreeTopic(DdsParticipant& participant) : participant_(participant.native()) {
    if (type_.register_type(participant_, kTypeName) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("Fast DDS refused the tree telemetry type");
    }
    if (auto* existing = participant_->lookup_topicdescription(format::kTreeTelemetryTopic)) {
      topic_ = dynamic_cast<fdds::Topic*>(existing);
    } else {
      topic_ = participant_->create_topic(format::kTreeTelemetryTopic, kTypeName,
                                          fdds::TOPIC_QOS_DEFAULT);
      owned_ = topic_ != nullptr;
    }
    if (!topic_) throw std::runtime_error("Fast DDS refused the tree telemetry topic");
  }
  ~TreeTopic() {
    if (owned_) participant_->delete_topic(topic_);
  }
  TreeTopic(const TreeTopic&) = delete;
  TreeTopic& operator=(const TreeTopic&) = delete;

  fdds::DomainParticipant* participant() const { return participant_; }
  fdds::Topic* topic() const { return topic_; }
  fdds::TypeSupport& type() { return type_; }

 private:
  fdds::DomainParticipant* participant_;
  fdds::TypeSupport type_ = sizedToSamples(new canopy_tree::TreeStatusPubSubType());
  fdds::Topic* topic_ = nullptr;
  bool owned_ = false;
};

template <class Qos>
void bestEffortKeepLast(Qos& q) {
  q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = kDepth;
}

}  // namespace

struct TreeTelemetryWriter::Impl {
  TreeTopic topic;
  fdds::Publisher* publisher = nullptr;
  fdds::DataWriter* writer = nullptr;
  mutable std::mutex mutex;
  TrafficCounters sent;

  explicit Impl(DdsParticipant& participant) : topic(participant) {
    fdds::PublisherQos pub = fdds::PUBLISHER_QOS_DEFAULT;
    if (!participant.options().partition.empty()) {
      pub.partition().push_back(participant.options().partition.c_str());
    }
    publisher = topic.participant()->create_publisher(pub);
    if (!publisher) throw std::runtime_error("Fast DDS refused a tree telemetry publisher");
    fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
    bestEffortKeepLast(qos);
    writer = publisher->create_datawriter(topic.topic(), qos);
    if (!writer) {
      topic.participant()->delete_publisher(publisher);
      throw std::runtime_error("Fast DDS refused the tree telemetry writer");
    }
  }
  ~Impl() {
    publisher->delete_datawriter(writer);
    topic.participant()->delete_publisher(publisher);
  }
};

TreeTelemetryWriter::TreeTelemetryWriter(DdsParticipant& participant)
    : impl_(std::make_unique<Impl>(participant)) {}
TreeTelemetryWriter::~TreeTelemetryWriter() = default;

void TreeTelemetryWriter::write(const TreeStatusSample& sample) {
  canopy_tree::TreeStatus wire;
  wire.host(sample.host);
  wire.seq(sample.seq);
  wire.time_ns(sample.time_ns);
  wire.transitions(sample.transitions);
  wire.status(sample.status);
  wire.finished(sample.finished);
  wire.instances().reserve(sample.instances.size());
  for (const TreeInstanceSample& i : sample.instances) {
    canopy_tree::ForEachInstance w;
    w.foreach_node(i.foreach_node);
    w.robot(i.robot);
    w.status(i.status);
    w.finished(i.finished);
    wire.instances().push_back(std::move(w));
  }
  wire.values(sample.values);
  std::lock_guard lock(impl_->mutex);
  ++impl_->sent.messages;
  impl_->sent.bytes += impl_->topic.type().get_serialized_size_provider(&wire)();
  impl_->writer->write(&wire);
}

TrafficCounters TreeTelemetryWriter::sent() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->sent;
}

int TreeTelemetryWriter::matchedReaders() const {
  fdds::PublicationMatchedStatus status;
  impl_->writer->get_publication_matched_status(status);
  return status.current_count;
}

struct TreeTelemetryReader::Impl final : fdds::DataReaderListener {
  TreeTopic topic;
  Callback callback;
  std::mutex mutex;
  fdds::Subscriber* subscriber = nullptr;
  fdds::DataReader* reader = nullptr;

  Impl(DdsParticipant& participant, Callback cb) : topic(participant), callback(std::move(cb)) {
    fdds::SubscriberQos sub = fdds::SUBSCRIBER_QOS_DEFAULT;
    if (!participant.options().partition.empty()) {
      sub.partition().push_back(participant.options().partition.c_str());
    }
    subscriber = topic.participant()->create_subscriber(sub);
    if (!subscriber) throw std::runtime_error("Fast DDS refused a tree telemetry subscriber");
    fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
    bestEffortKeepLast(qos);
    qos.resource_limits().max_instances = fdds::LENGTH_UNLIMITED;
    qos.resource_limits().max_samples = fdds::LENGTH_UNLIMITED;
    qos.resource_limits().max_samples_per_instance = kDepth;
    reader =
        subscriber->create_datareader(topic.topic(), qos, this, fdds::StatusMask::data_available());
    if (!reader) {
      topic.participant()->delete_subscriber(subscriber);
      throw std::runtime_error("Fast DDS refused the tree telemetry reader");
    }
  }
  ~Impl() override {
    reader->set_listener(nullptr);
    subscriber->delete_datareader(reader);
    topic.participant()->delete_subscriber(subscriber);
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  void on_data_available(fdds::DataReader* r) override {
    canopy_tree::TreeStatus wire;
    fdds::SampleInfo info;
    while (r->take_next_sample(&wire, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      TreeStatusSample s;
      s.host = wire.host();
      s.seq = wire.seq();
      s.time_ns = wire.time_ns();
      s.transitions = wire.transitions();
      s.status = wire.status();
      s.finished = wire.finished();
      s.instances.reserve(wire.instances().size());
      for (const canopy_tree::ForEachInstance& w : wire.instances()) {
        s.instances.push_back({w.foreach_node(), w.robot(), w.status(), w.finished()});
      }
      s.values = wire.values();
      std::lock_guard lock(mutex);
      if (callback) callback(s);
    }
  }
};

TreeTelemetryReader::TreeTelemetryReader(DdsParticipant& participant, Callback on_sample)
    : impl_(std::make_unique<Impl>(participant, std::move(on_sample))) {}
TreeTelemetryReader::~TreeTelemetryReader() = default;

int TreeTelemetryReader::matchedWriters() const {
  fdds::SubscriptionMatchedStatus status;
  impl_->reader->get_subscription_matched_status(status);
  return status.current_count;
}

}  // namespace canopy::dds
