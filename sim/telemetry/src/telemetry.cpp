// The only translation unit of canopy::sim that includes Fast DDS (and canopy::dds, for the
// agent's participant).

#include "canopy/sim/telemetry.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>

#include "canopy/dds/process_participant.h"
#include "sim_statePubSubTypes.h"

namespace canopy::sim {

namespace fdds = eprosima::fastdds::dds;

namespace {

constexpr const char* kTypeName = "canopy_sim::SimState";
constexpr std::int32_t kDepth = 16;

/// Telemetry's own participant, for processes without an agent (the launcher, tests): the
/// agents' participant settings (UDP only — Fast DDS's shared-memory transport aborts the process
/// when dozens of agents overload the machine —, the discovery server, the port range).
std::shared_ptr<dds::DdsParticipant> ownParticipant(const TelemetryOptions& options) {
  dds::ParticipantOptions p;
  p.domain_id = options.domain_id;
  p.discovery_server = options.discovery_server;
  p.name = "canopy-sim-telemetry";
  p.security = options.security;
  return std::make_shared<dds::DdsParticipant>(std::move(p));
}

/// The process's telemetry participant and topic, shared by its publisher and listeners: the
/// agent's participant when it set one for this domain, else one of telemetry's own. Also one of
/// its own when the agent's drops messages (a lossy network profile or loss bursts): telemetry
/// is the world's physics, what the robots' range sensors see, not the fleet's Wi-Fi, so a robot
/// whose link is lossy or cut is still a body the others sense (docs/simulator.md, "Network").
class Bus {
 public:
  static std::shared_ptr<Bus> acquire(const TelemetryOptions& options) {
    static std::mutex mutex;
    static std::map<std::pair<std::uint32_t, std::string>, std::weak_ptr<Bus>> buses;
    std::lock_guard lock(mutex);
    std::weak_ptr<Bus>& slot = buses[{options.domain_id, options.discovery_server}];
    if (auto bus = slot.lock()) return bus;
    auto bus = std::make_shared<Bus>(options);
    slot = bus;
    return bus;
  }

  explicit Bus(const TelemetryOptions& options) {
    holder_ = dds::processParticipant();
    const bool lossy = holder_ && holder_->options().network.testTransport() &&
                       options.security.identity_certificate.empty();
    if (!holder_ || holder_->domain() != options.domain_id || lossy) {
      holder_ = ownParticipant(options);
    }
    participant_ = holder_->native();
    if (type_.register_type(participant_, kTypeName) != ReturnCode_t::RETCODE_OK) {
      close();
      throw std::runtime_error("Fast DDS refused the telemetry type");
    }
    topic_ = participant_->create_topic(telemetryTopic(), kTypeName, fdds::TOPIC_QOS_DEFAULT);
    if (!topic_) {
      close();
      throw std::runtime_error(fmt::format("cannot create DDS topic '{}'", telemetryTopic()));
    }
  }
  ~Bus() { close(); }
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;

  fdds::DomainParticipant* participant() const { return participant_; }
  fdds::Topic* topic() const { return topic_; }

 private:
  /// Publishers and subscribers are gone by now (their owners hold this bus).
  void close() {
    if (!participant_) return;
    if (topic_) participant_->delete_topic(topic_);
    topic_ = nullptr;
    participant_->unregister_type(kTypeName);
    participant_ = nullptr;
    holder_.reset();
  }

  /// The agent's participant (kept alive while telemetry has entities on it), or telemetry's own.
  std::shared_ptr<dds::DdsParticipant> holder_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Topic* topic_ = nullptr;
  fdds::TypeSupport type_{new canopy_sim::SimStatePubSubType()};
};

fdds::PartitionQosPolicy partitionsAround(const TelemetryOptions& options,
                                          const TelemetryCell& centre) {
  fdds::PartitionQosPolicy partitions;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      partitions.push_back(telemetryPartition(options, {centre.x + dx, centre.y + dy}).c_str());
    }
  }
  return partitions;
}

/// Every cell's partition, and the one used without regions.
fdds::PartitionQosPolicy everyPartition(const TelemetryOptions& options) {
  TelemetryOptions plain = options;
  plain.cell_size = 0;
  const std::string single = telemetryPartition(plain, {});
  fdds::PartitionQosPolicy partitions;
  partitions.push_back(single.c_str());
  partitions.push_back((single + "/*").c_str());
  return partitions;
}

void reliableKeepLast(fdds::DataWriterQos& w) {
  w.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  // A reader that stopped acknowledging (a killed launcher) must not hold up the simulation.
  w.reliability().max_blocking_time = eprosima::fastrtps::Duration_t(0, 10'000'000);
  w.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  w.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  w.history().depth = kDepth;
}

void reliableKeepLast(fdds::DataReaderQos& r) {
  r.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  r.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  r.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  r.history().depth = kDepth;
  // One instance per robot: the default limit of 10 instances would drop the eleventh robot.
  r.resource_limits().max_instances = fdds::LENGTH_UNLIMITED;
  r.resource_limits().max_samples = fdds::LENGTH_UNLIMITED;
  r.resource_limits().max_samples_per_instance = kDepth;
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
  for (const RecentEvent& e : s.recent_events) {
    w.recent_event_ns().push_back(e.sim_time_ns);
    w.recent_events().push_back(e.text);
  }
  return w;
}

NavState navStateFrom(const std::string& name) {
  for (const NavState s :
       {NavState::Idle, NavState::Planning, NavState::Following, NavState::Spinning,
        NavState::BackingUp, NavState::Blocked, NavState::Off}) {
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
  const std::size_t n = std::min(w.recent_events().size(), w.recent_event_ns().size());
  for (std::size_t i = 0; i < n; ++i) {
    s.recent_events.push_back({w.recent_event_ns()[i], w.recent_events()[i]});
  }
  return s;
}

}  // namespace

std::string telemetryTopic() {
  return "/sim_state";
}

std::string telemetryPartition(const TelemetryOptions& options, const TelemetryCell& cell) {
  const std::string base = options.partition.empty() ? "sim" : options.partition + "/sim";
  if (options.cell_size <= 0) return base;
  return fmt::format("{}/{},{}", base, cell.x, cell.y);
}

TelemetryCell telemetryCellAt(const TelemetryOptions& options, double x, double y,
                              std::optional<TelemetryCell> current) {
  if (options.cell_size <= 0) return {};
  const double c = options.cell_size;
  const double h = std::clamp(options.hysteresis, 0.0, c / 4);
  if (current && x >= current->x * c - h && x < (current->x + 1) * c + h &&
      y >= current->y * c - h && y < (current->y + 1) * c + h) {
    return *current;
  }
  return {static_cast<int>(std::floor(x / c)), static_cast<int>(std::floor(y / c))};
}

struct TelemetryPublisher::Impl {
  TelemetryOptions options;
  std::shared_ptr<Bus> bus;
  fdds::Publisher* publisher = nullptr;
  fdds::DataWriter* writer = nullptr;
  mutable std::mutex mutex;
  std::optional<TelemetryCell> cell;

  Impl(const TelemetryOptions& o, const std::string& robot) : options(o), bus(Bus::acquire(o)) {
    // With regions, until the first sample says where the robot is, it is in a partition no
    // one listens to.
    fdds::PublisherQos pub = fdds::PUBLISHER_QOS_DEFAULT;
    if (options.cell_size > 0) {
      pub.partition().push_back((telemetryPartition(options, {}) + "-unplaced-" + robot).c_str());
    } else {
      cell = TelemetryCell{};
      pub.partition().push_back(telemetryPartition(options, {}).c_str());
    }
    publisher = bus->participant()->create_publisher(pub);
    if (!publisher) throw std::runtime_error("Fast DDS refused to create a publisher");
    fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
    reliableKeepLast(qos);
    writer = publisher->create_datawriter(bus->topic(), qos);
    if (!writer) {
      bus->participant()->delete_publisher(publisher);
      throw std::runtime_error("Fast DDS refused to create the telemetry writer");
    }
  }
  ~Impl() {
    publisher->delete_datawriter(writer);
    bus->participant()->delete_publisher(publisher);
  }

  /// Called with the mutex held.
  void moveTo(const RobotState& state) {
    const TelemetryCell next = telemetryCellAt(options, state.x, state.y, cell);
    if (cell && *cell == next) return;
    cell = next;
    fdds::PublisherQos qos;
    publisher->get_qos(qos);
    qos.partition().clear();
    qos.partition().push_back(telemetryPartition(options, next).c_str());
    publisher->set_qos(qos);
  }
};

TelemetryPublisher::TelemetryPublisher(const TelemetryOptions& options, const std::string& robot)
    : impl_(std::make_unique<Impl>(options, robot)) {}
TelemetryPublisher::~TelemetryPublisher() = default;

void TelemetryPublisher::publish(const RobotState& state) {
  canopy_sim::SimState sample = toWire(state);
  std::lock_guard lock(impl_->mutex);
  impl_->moveTo(state);
  impl_->writer->write(&sample);
}

int TelemetryPublisher::matchedReaders() const {
  fdds::PublicationMatchedStatus status;
  impl_->writer->get_publication_matched_status(status);
  return status.current_count;
}

TelemetryCell TelemetryPublisher::cell() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->cell.value_or(TelemetryCell{});
}

struct TelemetryListener::Impl final : fdds::DataReaderListener {
  TelemetryOptions options;
  std::shared_ptr<Bus> bus;
  Callback callback;
  std::mutex mutex;  ///< Serialises callbacks from the reader's threads.
  fdds::Subscriber* subscriber = nullptr;
  fdds::DataReader* reader = nullptr;
  bool everything = false;
  std::mutex move_mutex;
  std::optional<TelemetryCell> cell;

  Impl(const TelemetryOptions& o, Callback cb, std::optional<TelemetryCell> around)
      : options(o), bus(Bus::acquire(o)), callback(std::move(cb)), everything(!around) {
    if (around) cell = *around;
    fdds::SubscriberQos sub = fdds::SUBSCRIBER_QOS_DEFAULT;
    sub.partition() = everything ? everyPartition(options) : partitionsAround(options, *cell);
    subscriber = bus->participant()->create_subscriber(sub);
    if (!subscriber) throw std::runtime_error("Fast DDS refused to create a subscriber");
    fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
    reliableKeepLast(qos);
    // A robot listening to its neighbours takes them best effort: a pose that is lost is
    // replaced a telemetry period later, and the writers then keep no acknowledgement state for
    // it. Fast DDS 2.9's reliable reader also makes a gettid system call at every step of a
    // sample's way through it (WriterProxy::get_thread_id), which was most of a shared robot
    // process's CPU at 30 robots (docs/performance.md). The launcher hears everything, reliably
    // unless it asked not to (a large fleet: TelemetryOptions::reliable).
    if (!everything || !options.reliable) {
      qos.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    }
    reader =
        subscriber->create_datareader(bus->topic(), qos, this, fdds::StatusMask::data_available());
    if (!reader) {
      bus->participant()->delete_subscriber(subscriber);
      throw std::runtime_error("Fast DDS refused to create a telemetry reader");
    }
  }
  ~Impl() override {
    // Stop callbacks before the callback's captures go away.
    reader->set_listener(nullptr);
    subscriber->delete_datareader(reader);
    bus->participant()->delete_subscriber(subscriber);
  }

  void on_data_available(fdds::DataReader* r) override {
    canopy_sim::SimState sample;
    fdds::SampleInfo info;
    while (r->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      const RobotState state = fromWire(sample);
      std::lock_guard lock(mutex);
      if (callback) callback(state);
    }
  }
};

TelemetryListener::TelemetryListener(const TelemetryOptions& options, Callback on_sample)
    : impl_(std::make_unique<Impl>(options, std::move(on_sample), std::nullopt)) {}

TelemetryListener::TelemetryListener(const TelemetryOptions& options, Callback on_sample, double x,
                                     double y)
    : impl_(std::make_unique<Impl>(options, std::move(on_sample), telemetryCellAt(options, x, y))) {
}

TelemetryListener::~TelemetryListener() = default;

void TelemetryListener::listenAround(double x, double y) {
  if (impl_->everything || impl_->options.cell_size <= 0) return;
  std::lock_guard lock(impl_->move_mutex);
  const TelemetryCell next = telemetryCellAt(impl_->options, x, y, impl_->cell);
  if (impl_->cell && *impl_->cell == next) return;
  impl_->cell = next;
  fdds::SubscriberQos qos;
  impl_->subscriber->get_qos(qos);
  qos.partition() = partitionsAround(impl_->options, next);
  impl_->subscriber->set_qos(qos);
}

int TelemetryListener::matchedWriters() const {
  fdds::SubscriptionMatchedStatus status;
  impl_->reader->get_subscription_matched_status(status);
  return status.current_count;
}

}  // namespace canopy::sim
