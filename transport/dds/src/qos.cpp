#include "canopy/dds/qos.h"

#include <algorithm>

namespace canopy::dds {

namespace fdds = eprosima::fastdds::dds;

namespace {

eprosima::fastrtps::Duration_t toDds(std::chrono::milliseconds ms) {
  return eprosima::fastrtps::Duration_t(static_cast<double>(ms.count()) / 1000.0);
}

/// The policies writers and readers share.
template <class Qos>
Qos channelQos(Qos q, std::chrono::milliseconds lease) {
  // Every goal is an instance of the keyed status topic: Fast DDS's default
  // of 10 instances stalled a channel at its 11th goal. 0 means unlimited.
  q.resource_limits().max_instances = 0;
  q.resource_limits().max_samples = 0;
  // Fast DDS reserves 100 samples (and as many payloads and sample objects) per reader up
  // front; a channel holds a few goals at a time (the server keeps the newest 8).
  q.resource_limits().allocated_samples = 8;
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 1;
  q.liveliness().kind = fdds::AUTOMATIC_LIVELINESS_QOS;
  q.liveliness().lease_duration = toDds(lease);
  // history_memory_policy stays PREALLOCATED_WITH_REALLOC, whose payloads start at the type's
  // size and grow (sizedToSamples makes that size small): with Fast DDS 2.9's DYNAMIC_RESERVE or
  // DYNAMIC_REUSABLE modes a keyed writer stopped delivering right after its first
  // unregister_instance (docs/performance.md).
  return q;
}

}  // namespace

fdds::DataWriterQos actionWriterQos(std::chrono::milliseconds lease) {
  fdds::DataWriterQos q = channelQos(fdds::DATAWRITER_QOS_DEFAULT, lease);
  q.liveliness().announcement_period = toDds(lease / 4);
  // A lost sample is repaired when a heartbeat makes the reader ask for it: Fast DDS's 3 s
  // period made a goal on a lossy link wait seconds (docs/protocol.md, "Lossy networks"). The
  // periodic heartbeat runs only while a sample is unacknowledged: on a healthy link, once per
  // sample of a writer whose history is not full (docs/protocol.md, QoS).
  q.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, 100'000'000);
  return q;
}

fdds::DataReaderQos actionReaderQos(std::chrono::milliseconds lease) {
  return channelQos(fdds::DATAREADER_QOS_DEFAULT, lease);
}

fdds::DataWriterQos presenceWriterQos(std::chrono::milliseconds lease) {
  fdds::DataWriterQos q = actionWriterQos(lease);
  q.resource_limits().max_instances = 1;
  q.resource_limits().max_samples = 1;
  q.resource_limits().max_samples_per_instance = 1;
  q.resource_limits().allocated_samples = 1;
  return q;
}

fdds::TypeSupport sizedToSamples(fdds::TopicDataType* type) {
  type->m_typeSize = std::min(type->m_typeSize, kInitialPayloadBytes);
  return fdds::TypeSupport(type);
}

}  // namespace canopy::dds
