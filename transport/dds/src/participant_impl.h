#pragma once

#include <atomic>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <memory>

#include "canopy/dds/participant.h"

namespace canopy::dds {

struct DdsParticipant::Impl {
  eprosima::fastdds::dds::DomainParticipant* participant = nullptr;
  eprosima::fastdds::dds::Publisher* publisher = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber = nullptr;
  eprosima::fastdds::dds::TypeSupport command_type;
  eprosima::fastdds::dds::TypeSupport status_type;
  eprosima::fastdds::dds::TypeSupport state_type;
  std::chrono::milliseconds lease{1000};
  std::chrono::microseconds coalescing{2000};
  /// The burst loss in percent and a count of the messages the transport's filter has seen
  /// (the number of its next loss draw), shared with that filter.
  struct Burst {
    std::atomic<std::uint32_t> percent{0};
    std::atomic<std::uint64_t> messages{0};
  };
  std::shared_ptr<Burst> burst = std::make_shared<Burst>();

  /// The topic `name`, created on first use (a process may hold both ends of one channel).
  eprosima::fastdds::dds::Topic* topic(const std::string& name, const std::string& type);
};

}  // namespace canopy::dds
