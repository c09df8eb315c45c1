#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastdds/rtps/transport/test_UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fmt/format.h>

#include <algorithm>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <filesystem>
#include <mutex>
#include <stdexcept>

#include "canopy/dds/process_participant.h"
#include "canopy/dds/qos.h"
#include "canopy_actionPubSubTypes.h"
#include "participant_impl.h"

namespace canopy::dds {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

namespace {

// `fastdds discovery -i 0` announces this GUID prefix.
constexpr const char* kDiscoveryServerPrefix = "44.53.00.5f.45.50.52.4f.53.49.4d.41";

void useDiscoveryServer(fdds::DomainParticipantQos& qos, const std::string& address) {
  const auto colon = address.rfind(':');
  if (colon == std::string::npos) {
    throw std::runtime_error(fmt::format("discovery server '{}' is not ip:port", address));
  }
  rtps::RemoteServerAttributes server;
  server.ReadguidPrefix(kDiscoveryServerPrefix);
  rtps::Locator_t locator;
  rtps::IPLocator::setIPv4(locator, address.substr(0, colon));
  locator.port = static_cast<std::uint32_t>(std::stoul(address.substr(colon + 1)));
  server.metatrafficUnicastLocatorList.push_back(locator);
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  discovery.discoveryProtocol = rtps::DiscoveryProtocol_t::CLIENT;
  discovery.m_DiscoveryServers.push_back(server);
}

std::string fileUri(const std::string& path) {
  return "file://" + std::filesystem::absolute(path).string();
}

/// The property names of Fast DDS 2.9's builtin security plugins.
void useSecurity(fdds::DomainParticipantQos& qos, const ParticipantSecurity& s) {
  auto& p = qos.properties().properties();
  p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", fileUri(s.identity_ca));
  p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate",
                 fileUri(s.identity_certificate));
  p.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", fileUri(s.private_key));
  if (!s.identity_crl.empty()) {
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_crl", fileUri(s.identity_crl));
  }
  p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca",
                 fileUri(s.permissions_ca.empty() ? s.identity_ca : s.permissions_ca));
  p.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", fileUri(s.governance));
  p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", fileUri(s.permissions));
  p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

/// One draw of the loss: splitmix64 of the participant's seed and the message's number, so the
/// drops are independent of one another (not Fast DDS's evenly spread counter, which locks step
/// with a periodic exchange: docs/protocol.md, "Lossy networks") and a participant's sequence
/// of draws repeats.
std::uint64_t lossDraw(std::uint64_t seed, std::uint64_t n) {
  std::uint64_t z = seed + (n + 1) * 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// UDPv4, or Fast DDS's test UDPv4 transport when the profile drops messages: the same
/// transport with a filter on its send path that drops each message with the profile's `loss`
/// and the burst's, independently, and Fast DDS's counters per submessage kind.
std::shared_ptr<eprosima::fastdds::rtps::TransportDescriptorInterface> udpTransport(
    const ParticipantOptions& o, const std::shared_ptr<DdsParticipant::Impl::Burst>& burst) {
  const NetworkProfile& network = o.network;
  if (!network.testTransport()) {
    return std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  }
  auto lossy = std::make_shared<eprosima::fastdds::rtps::test_UDPv4TransportDescriptor>();
  const double base_kept = 1.0 - network.loss / 100.0;
  const std::uint64_t seed = std::hash<std::string>{}(o.name) ^ o.domain_id;
  lossy->messages_filter_ = [burst, base_kept, seed](eprosima::fastrtps::rtps::CDRMessage_t&) {
    const double kept = base_kept * (1.0 - burst->percent.load(std::memory_order_relaxed) / 100.0);
    if (kept >= 1.0) return false;
    const std::uint64_t n = burst->messages.fetch_add(1, std::memory_order_relaxed);
    constexpr std::uint64_t kScale = 1'000'000;
    return lossDraw(seed, n) % kScale >= static_cast<std::uint64_t>(kept * kScale);
  };
  lossy->dropDataMessagesPercentage = network.data;
  lossy->dropDataFragMessagesPercentage = network.data_frag;
  lossy->dropHeartbeatMessagesPercentage = network.heartbeat;
  lossy->dropAckNackMessagesPercentage = network.acknack;
  lossy->dropGapMessagesPercentage = network.gap;
  return lossy;
}

fdds::DomainParticipantQos participantQos(
    const ParticipantOptions& o, const std::shared_ptr<DdsParticipant::Impl::Burst>& burst) {
  fdds::DomainParticipantQos qos;
  qos.name(o.name);
  qos.transport().use_builtin_transports = false;
  if (o.transport == Transport::SharedMemory) {
    if (o.network.testTransport()) {
      throw std::runtime_error("a network profile needs the UDPv4 transport, not shared memory");
    }
    qos.transport().user_transports.push_back(
        std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
  } else {
    qos.transport().user_transports.push_back(udpTransport(o, burst));
  }
  // Each participant on a host takes the next free metatraffic port of its domain; Fast DDS gives
  // up after 100 taken ones, so the 101st agent on one machine silently discovered nobody.
  qos.wire_protocol().builtin.mutation_tries = 1000;
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  // Ten announcements in the first 200 ms, so that a lost one does not wait for the periodic
  // announcement; a participant that hears a new one answers it at once (Fast DDS resends its
  // own announcement to every participant it discovers).
  discovery.initial_announcements.count = 10;
  discovery.initial_announcements.period = eprosima::fastrtps::Duration_t(0, 20'000'000);
  // The periodic announcement then only renews the participant's lease (Fast DDS's 20 s; an
  // agent's loss is told within the agent's lease by its presence beats and its writers'
  // liveliness, not by this) and repairs a discovery whose every initial message was lost. It was
  // 0.5 s: 4 of an idle agent's datagrams a second and about 6 of its wake-ups
  // (docs/performance.md).
  discovery.leaseDuration_announcementperiod = eprosima::fastrtps::Duration_t(2, 0);
  if (!o.discovery_server.empty()) useDiscoveryServer(qos, o.discovery_server);
  if (o.security.enabled()) useSecurity(qos, o.security);
  return qos;
}

std::mutex process_mutex;
std::shared_ptr<DdsParticipant> process_participant;  // guarded by process_mutex

}  // namespace

std::shared_ptr<DdsParticipant> processParticipant() {
  std::lock_guard lock(process_mutex);
  return process_participant;
}

void setProcessParticipant(std::shared_ptr<DdsParticipant> participant) {
  std::lock_guard lock(process_mutex);
  process_participant = std::move(participant);
}

fdds::Topic* DdsParticipant::Impl::topic(const std::string& name, const std::string& type) {
  if (auto* d = participant->lookup_topicdescription(name)) return static_cast<fdds::Topic*>(d);
  auto* t = participant->create_topic(name, type, fdds::TOPIC_QOS_DEFAULT);
  if (!t) throw std::runtime_error(fmt::format("cannot create DDS topic '{}'", name));
  return t;
}

DdsParticipant::DdsParticipant(ParticipantOptions options)
    : options_(std::move(options)), impl_(std::make_unique<Impl>()) {
  if (options_.domain_id > 232) {
    throw std::runtime_error(fmt::format("DDS domain id {} is above 232", options_.domain_id));
  }
  impl_->lease = options_.liveliness_lease;
  impl_->coalescing = options_.status_coalescing;
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  impl_->participant =
      factory->create_participant(options_.domain_id, participantQos(options_, impl_->burst));
  if (!impl_->participant) {
    throw std::runtime_error(options_.security.enabled()
                                 ? "Fast DDS refused to create a secured participant (its "
                                   "security plugins rejected the certificate or permissions)"
                                 : "Fast DDS refused to create a participant");
  }
  impl_->command_type = sizedToSamples(new canopy_wire::CommandSamplePubSubType());
  impl_->status_type = sizedToSamples(new canopy_wire::StatusSamplePubSubType());
  impl_->state_type = sizedToSamples(new canopy_wire::StateSamplePubSubType());
  impl_->command_type.register_type(impl_->participant);
  impl_->status_type.register_type(impl_->participant);
  impl_->state_type.register_type(impl_->participant);
  fdds::PublisherQos pub = fdds::PUBLISHER_QOS_DEFAULT;
  fdds::SubscriberQos sub = fdds::SUBSCRIBER_QOS_DEFAULT;
  if (!options_.partition.empty()) {
    pub.partition().push_back(options_.partition.c_str());
    sub.partition().push_back(options_.partition.c_str());
  }
  impl_->publisher = impl_->participant->create_publisher(pub);
  impl_->subscriber = impl_->participant->create_subscriber(sub);
  if (!impl_->publisher || !impl_->subscriber) {
    throw std::runtime_error("Fast DDS refused to create a publisher or subscriber");
  }
}

void DdsParticipant::setBurstLoss(std::uint8_t percent) {
  if (!options_.network.bursts) {
    throw std::runtime_error(
        "loss bursts need a participant made for them (NetworkProfile::bursts)");
  }
  impl_->burst->percent.store(std::min<std::uint32_t>(percent, 100));
}

eprosima::fastdds::dds::DomainParticipant* DdsParticipant::native() const {
  return impl_->participant;
}

DdsParticipant::~DdsParticipant() {
  if (!impl_->participant) return;
  impl_->participant->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(impl_->participant);
}

}  // namespace canopy::dds
