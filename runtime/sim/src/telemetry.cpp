// The only translation unit of canopy::sim that includes Fast DDS.

#include "canopy/sim/telemetry.h"

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fmt/format.h>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <memory>
#include <mutex>
#include <stdexcept>

#include "sim_statePubSubTypes.h"

namespace canopy::sim {

namespace fdds = eprosima::fastdds::dds;

namespace {

constexpr const char* kTypeName = "canopy_sim::SimState";

/// A participant with its publisher/subscriber in the options' partition, and the type.
struct Participant {
  fdds::DomainParticipant* participant = nullptr;
  fdds::Publisher* publisher = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  fdds::TypeSupport type{new canopy_sim::SimStatePubSubType()};

  Participant(const TelemetryOptions& options, const std::string& name) {
    if (options.domain_id > 232) {
      throw std::runtime_error(fmt::format("DDS domain id {} is above 232", options.domain_id));
    }
    fdds::DomainParticipantQos qos;
    qos.name(name);
    auto& discovery = qos.wire_protocol().builtin.discovery_config;
    // A missed first announcement is otherwise repaired only by the 3 s periodic one.
    discovery.initial_announcements.count = 10;
    discovery.initial_announcements.period = eprosima::fastrtps::Duration_t(0, 20'000'000);
    // UDP only, like the action channels: Fast DDS's shared-memory transport aborts the process
    // ("Interprocess mutex timeout") when dozens of agents overload the machine.
    qos.transport().use_builtin_transports = false;
    qos.transport().user_transports.push_back(
        std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
    participant =
        fdds::DomainParticipantFactory::get_instance()->create_participant(options.domain_id, qos);
    if (!participant) throw std::runtime_error("Fast DDS refused to create a participant");
    type.register_type(participant, kTypeName);
    fdds::PublisherQos pub = fdds::PUBLISHER_QOS_DEFAULT;
    fdds::SubscriberQos sub = fdds::SUBSCRIBER_QOS_DEFAULT;
    if (!options.partition.empty()) {
      pub.partition().push_back(options.partition.c_str());
      sub.partition().push_back(options.partition.c_str());
    }
    publisher = participant->create_publisher(pub);
    subscriber = participant->create_subscriber(sub);
    if (!publisher || !subscriber) {
      close();
      throw std::runtime_error("Fast DDS refused to create a publisher or subscriber");
    }
  }
  ~Participant() { close(); }
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  fdds::Topic* topic(const std::string& robot) {
    const std::string name = telemetryTopic(robot);
    if (auto* d = participant->lookup_topicdescription(name)) return static_cast<fdds::Topic*>(d);
    auto* t = participant->create_topic(name, kTypeName, fdds::TOPIC_QOS_DEFAULT);
    if (!t) throw std::runtime_error(fmt::format("cannot create DDS topic '{}'", name));
    return t;
  }

  void close() {
    if (!participant) return;
    participant->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant);
    participant = nullptr;
  }
};

void reliableKeepLast(fdds::DataWriterQos& w) {
  w.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  // A reader that stopped acknowledging (a killed launcher) must not hold up the simulation.
  w.reliability().max_blocking_time = eprosima::fastrtps::Duration_t(0, 10'000'000);
  w.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  w.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  w.history().depth = 16;
}

void reliableKeepLast(fdds::DataReaderQos& r) {
  r.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  r.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  r.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  r.history().depth = 16;
}

canopy_sim::SimState toWire(const RobotState& s) {
  canopy_sim::SimState w;
  w.robot(s.robot);
  w.sim_time_ns(s.sim_time_ns);
  w.x(s.x);
  w.y(s.y);
  w.yaw(s.yaw);
  w.v(s.v);
  w.w(s.w);
  w.radius(s.radius);
  w.battery(s.battery);
  w.charging(s.charging);
  w.has_goal(s.has_goal);
  w.goal_x(s.goal_x);
  w.goal_y(s.goal_y);
  w.goal_yaw(s.goal_yaw);
  w.nav_state(toString(s.nav_state));
  w.distance(s.distance);
  w.goals_reached(s.goals_reached);
  w.event_seq(s.event_seq);
  w.last_event(s.last_event);
  return w;
}

NavState navStateFrom(const std::string& name) {
  for (const NavState s : {NavState::Idle, NavState::Planning, NavState::Following,
                           NavState::Spinning, NavState::BackingUp, NavState::Blocked}) {
    if (name == toString(s)) return s;
  }
  return NavState::Idle;
}

RobotState fromWire(const canopy_sim::SimState& w) {
  RobotState s;
  s.robot = w.robot();
  s.sim_time_ns = w.sim_time_ns();
  s.x = w.x();
  s.y = w.y();
  s.yaw = w.yaw();
  s.v = w.v();
  s.w = w.w();
  s.radius = w.radius();
  s.battery = w.battery();
  s.charging = w.charging();
  s.has_goal = w.has_goal();
  s.goal_x = w.goal_x();
  s.goal_y = w.goal_y();
  s.goal_yaw = w.goal_yaw();
  s.nav_state = navStateFrom(w.nav_state());
  s.distance = w.distance();
  s.goals_reached = w.goals_reached();
  s.event_seq = w.event_seq();
  s.last_event = w.last_event();
  return s;
}

}  // namespace

std::string telemetryTopic(const std::string& robot) {
  return "/" + robot + "/sim_state";
}

struct TelemetryPublisher::Impl {
  Participant participant;
  fdds::DataWriter* writer = nullptr;
  std::mutex mutex;
  Impl(const TelemetryOptions& options, const std::string& robot)
      : participant(options, "canopy-sim-" + robot) {
    fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
    reliableKeepLast(qos);
    writer = participant.publisher->create_datawriter(participant.topic(robot), qos);
    if (!writer) throw std::runtime_error("Fast DDS refused to create the telemetry writer");
  }
};

TelemetryPublisher::TelemetryPublisher(const TelemetryOptions& options, const std::string& robot)
    : impl_(std::make_unique<Impl>(options, robot)) {}
TelemetryPublisher::~TelemetryPublisher() = default;

void TelemetryPublisher::publish(const RobotState& state) {
  canopy_sim::SimState sample = toWire(state);
  std::lock_guard lock(impl_->mutex);
  impl_->writer->write(&sample);
}

int TelemetryPublisher::matchedReaders() const {
  fdds::PublicationMatchedStatus status;
  impl_->writer->get_publication_matched_status(status);
  return status.current_count;
}

struct TelemetryListener::Impl final : fdds::DataReaderListener {
  Participant participant;
  Callback callback;
  std::mutex mutex;  ///< Serialises callbacks from the readers' threads.
  std::vector<fdds::DataReader*> readers;

  Impl(const TelemetryOptions& options, Callback cb)
      : participant(options, "canopy-sim-listener"), callback(std::move(cb)) {}

  void on_data_available(fdds::DataReader* reader) override {
    canopy_sim::SimState sample;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      const RobotState state = fromWire(sample);
      std::lock_guard lock(mutex);
      if (callback) callback(state);
    }
  }
};

TelemetryListener::TelemetryListener(const TelemetryOptions& options,
                                     const std::vector<std::string>& robots, Callback on_sample)
    : impl_(std::make_unique<Impl>(options, std::move(on_sample))) {
  fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
  reliableKeepLast(qos);
  for (const std::string& robot : robots) {
    auto* reader = impl_->participant.subscriber->create_datareader(
        impl_->participant.topic(robot), qos, impl_.get(), fdds::StatusMask::data_available());
    if (!reader) throw std::runtime_error("Fast DDS refused to create a telemetry reader");
    impl_->readers.push_back(reader);
  }
}

TelemetryListener::~TelemetryListener() {
  // Stop callbacks before the callback's captures go away.
  for (auto* reader : impl_->readers) reader->set_listener(nullptr);
  impl_->participant.close();
}

int TelemetryListener::matchedWriters() const {
  int total = 0;
  for (auto* reader : impl_->readers) {
    fdds::SubscriptionMatchedStatus status;
    reader->get_subscription_matched_status(status);
    total += status.current_count;
  }
  return total;
}

}  // namespace canopy::sim
