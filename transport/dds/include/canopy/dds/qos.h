#pragma once
/// The QoS of every action-channel writer and reader (docs/protocol.md):
/// reliable, transient-local, keep-last 1, automatic liveliness with `lease`,
/// unlimited instances. Includes Fast DDS headers, so only code that creates
/// DDS entities includes it (the endpoints, and the benchmark that compares a
/// raw ping-pong under the very same QoS).

#include <chrono>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

namespace canopy::dds {

eprosima::fastdds::dds::DataWriterQos actionWriterQos(std::chrono::milliseconds lease);
/// A reader's requested lease must be at least the writers' offered one for them to match.
eprosima::fastdds::dds::DataReaderQos actionReaderQos(std::chrono::milliseconds lease);

}  // namespace canopy::dds
