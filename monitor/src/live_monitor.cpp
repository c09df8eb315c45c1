#include "canopy/monitor/live_monitor.h"

#include <algorithm>

#include "canopy/agent/bundle_identity.h"
#include "canopy/dds/channel_observer.h"
#include "canopy/dds/process_participant.h"
#include "canopy/dds/tree_telemetry.h"
#include "canopy/monitor/page_files.h"
#include "canopy/sim/telemetry.h"

namespace canopy::monitor {

namespace {

/// The agents' channel partition: their channels and tree telemetry are in a partition of
/// their bundle's digest (agent/bundle_identity.h), so the monitor of a bundle meets only them.
dds::ParticipantOptions participantOptions(const LiveOptions& o, const std::string& bundle_dir) {
  dds::ParticipantOptions p;
  p.domain_id = o.domain_id;
  p.partition = agent::channelPartition(o.partition, agent::bundleDigest(bundle_dir));
  p.discovery_server = o.discovery_server;
  p.name = "canopy-monitor";
  p.security = o.security;
  return p;
}

}  // namespace

LiveMonitor::LiveMonitor(FleetDescription fleet, LiveOptions options)
    : fleet_(std::move(fleet)), options_(std::move(options)), state_(fleet_) {
  nlohmann::json frame = fleetJson(fleet_);
  frame["type"] = "fleet";
  frame["mode"] = "live";
  frame["version"] = 1;
  if (options_.security.enabled()) {
    frame["warnings"] = {
        "a secured fleet: its trees and channels are not shown, an observer's permissions grant "
        "/sim_state only (docs/security.md)"};
  }
  for (const format::BundleSource& source : fleet_.manifest.sources) {
    if (!source.path.starts_with("std/")) frame["program"] = source.path;
  }
  fleet_frame_ = frame.dump();

  participant_ =
      std::make_shared<dds::DdsParticipant>(participantOptions(options_, fleet_.bundle_dir));
  // The simulator's telemetry puts its reader on this participant (one per process).
  dds::setProcessParticipant(participant_);
  // A secured fleet's permissions let an observer read /sim_state only (docs/security.md).
  if (!options_.security.enabled()) {
    trees_ = std::make_unique<dds::TreeTelemetryReader>(
        *participant_, [this](const dds::TreeStatusSample& s) { state_.addTree(s); });
    std::vector<std::string> channels;
    for (const format::BundleChannel& c : fleet_.manifest.channels) {
      // A `for each` robot's channel is named only once the robot joins.
      if (!c.name.starts_with("~")) channels.push_back(c.name);
    }
    channels_ = std::make_unique<dds::ChannelObserver>(
        *participant_, channels, [this](const dds::ChannelSample& s) { state_.addChannel(s); });
  }
  sim::TelemetryOptions telemetry;
  telemetry.domain_id = options_.domain_id;
  telemetry.partition = options_.partition;
  telemetry.discovery_server = options_.discovery_server;
  telemetry.security = options_.security;
  robots_ = std::make_unique<sim::TelemetryListener>(
      telemetry, [this](const sim::RobotState& s) { state_.addRobot(s); });

  auto api = [this](std::string_view path, std::string_view) -> std::optional<HttpReply> {
    if (path == "/api/mode") return HttpReply{200, "application/json", R"({"mode":"live"})"};
    if (path == "/api/fleet") return HttpReply{200, "application/json", fleet_frame_};
    return std::nullopt;
  };
  server_ = std::make_unique<WebServer>(options_.server, pageFiles(), api,
                                        [this] { return fleet_frame_; });
  publisher_ = std::thread([this] { publishLoop(); });
}

LiveMonitor::~LiveMonitor() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  publisher_.join();
  server_.reset();
  robots_.reset();
  channels_.reset();
  trees_.reset();
  dds::setProcessParticipant(nullptr);
  participant_.reset();
}

void LiveMonitor::publishLoop() {
  auto last = std::chrono::steady_clock::now();
  // On a fixed schedule, not a period after each frame: on a loaded machine the thread wakes
  // late, and waiting a whole period after that would lose the rate.
  auto next = last + options_.period;
  std::unique_lock lock(mutex_);
  while (!wake_.wait_until(lock, next, [this] { return stop_; })) {
    const auto now = std::chrono::steady_clock::now();
    next = std::max(next + options_.period, now);
    state_.expire(now);
    if (!state_.changed() && now - last < std::chrono::seconds(1)) continue;
    last = now;
    server_->broadcast(state_.state().dump());
    ++frames_;
  }
}

}  // namespace canopy::monitor
