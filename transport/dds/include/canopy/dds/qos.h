#pragma once
/// The QoS of every action-channel writer and reader (docs/protocol.md):
/// reliable, transient-local, keep-last 1, automatic liveliness with `lease`,
/// unlimited instances. Includes Fast DDS headers, so only code that creates
/// DDS entities includes it (the endpoints, and the benchmark that compares a
/// raw ping-pong under the very same QoS).

#include <chrono>
#include <cstdint>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

namespace canopy::dds {

eprosima::fastdds::dds::DataWriterQos actionWriterQos(std::chrono::milliseconds lease);
/// A reader's requested lease must be at least the writers' offered one for them to match.
eprosima::fastdds::dds::DataReaderQos actionReaderQos(std::chrono::milliseconds lease);

/// The writers of presence (one instance each: the agent's host): as the action channels', with
/// a history of one sample, so that it is full after the first beat and Fast DDS sends every beat
/// with a heartbeat, which the reader acknowledges at once. With room for more samples a beat
/// waited for the periodic heartbeat (100 ms) to be acknowledged: a second datagram and more
/// wake-ups per beat on each side, four beats a second.
eprosima::fastdds::dds::DataWriterQos presenceWriterQos(std::chrono::milliseconds lease);

/// The bytes a payload of canopy's own types starts with; a larger sample grows its buffer.
inline constexpr std::uint32_t kInitialPayloadBytes = 512;

/// `type`, whose payloads start at kInitialPayloadBytes instead of the type's maximum serialized
/// size. fastddsgen bounds our unbounded sequences and strings at 100 elements and 255
/// characters, so that maximum is 2.7 MB for a command, status or state sample, 53 kB for
/// presence and 105 kB for tree telemetry; Fast DDS's PREALLOCATED_WITH_REALLOC history gave
/// every payload (a reader's 100 reserved ones, each write, each unregister_instance) a buffer of
/// that size: most of a shared robot process's resident memory (docs/performance.md, "A hundred
/// robots on one machine") and a large calloc per write. In that mode the size is only the
/// first allocation (nothing is refused above it; PREALLOCATED_MEMORY_MODE alone checks it), and
/// every participant that registers the type must give it the same size, so every endpoint of
/// canopy's types takes it from here.
eprosima::fastdds::dds::TypeSupport sizedToSamples(eprosima::fastdds::dds::TopicDataType* type);

}  // namespace canopy::dds
