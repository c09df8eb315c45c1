#pragma once

/// `canopy monitor BUNDLE`: a running fleet's page. It joins the fleet's domain and partition
/// with a participant of its own that only reads — tree telemetry (dds/tree_telemetry.h), the
/// simulator's telemetry (sim/telemetry.h) and every channel's command, state and status
/// (dds/channel_observer.h) — feeds a LiveState, and pushes its "state" message to the page's
/// WebSockets at most every `period`, only when something changed (and at least once a second,
/// so a page sees the clock move).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "canopy/dds/participant.h"
#include "canopy/monitor/fleet_description.h"
#include "canopy/monitor/live_state.h"
#include "canopy/monitor/web_server.h"

namespace canopy::dds {
class ChannelObserver;
class TreeTelemetryReader;
}  // namespace canopy::dds
namespace canopy::sim {
class TelemetryListener;
}

namespace canopy::monitor {

struct LiveOptions {
  std::uint32_t domain_id = 0;
  std::string partition;
  std::string discovery_server;  ///< "ip:port"; empty: multicast discovery.
  dds::ParticipantSecurity security;
  std::chrono::milliseconds period{100};
  WebServerOptions server;
};

class LiveMonitor {
 public:
  /// Throws std::runtime_error when DDS or the server cannot start.
  LiveMonitor(FleetDescription fleet, LiveOptions options);
  ~LiveMonitor();
  LiveMonitor(const LiveMonitor&) = delete;
  LiveMonitor& operator=(const LiveMonitor&) = delete;

  std::uint16_t port() const { return server_->port(); }
  WebServerStats stats() const { return server_->stats(); }
  std::uint64_t framesPublished() const { return frames_; }

 private:
  void publishLoop();

  FleetDescription fleet_;
  LiveOptions options_;
  LiveState state_;
  std::string fleet_frame_;
  std::shared_ptr<dds::DdsParticipant> participant_;
  std::unique_ptr<dds::TreeTelemetryReader> trees_;
  std::unique_ptr<dds::ChannelObserver> channels_;
  std::unique_ptr<sim::TelemetryListener> robots_;
  std::unique_ptr<WebServer> server_;
  std::atomic<std::uint64_t> frames_{0};
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread publisher_;
};

}  // namespace canopy::monitor
