#pragma once

/// Telemetry over Fast DDS (the only place canopy::sim includes Fast DDS is telemetry.cpp):
/// every robot publishes its RobotState on the one keyed topic `/sim_state` (key: the robot's
/// name); robots listen to the robots near them, to see them as moving obstacles, and the
/// launcher listens to all of them to show progress and draw trajectories. Reliable, volatile,
/// keep last 16 per robot.
///
/// Regions keep the traffic O(N): with a `cell_size`, the floor is cut into square cells and a
/// robot publishes in its cell's DDS partition and listens to its own and the eight neighbouring
/// cells' partitions, moving both as it crosses cells; the launcher listens to every cell (a
/// wildcard partition). A robot hears every robot within `cell_size - 2 × hysteresis` of it.
///
/// One DDS participant per process: publisher and listener share it, and when the agent of the
/// process has set its participant (canopy/dds/process_participant.h) for the same domain,
/// telemetry puts its own publisher, subscriber and topic on that one. Otherwise (the launcher,
/// tests) it makes one, UDPv4 only, like the agents'.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "canopy/dds/participant.h"
#include "canopy/sim/robot_state.h"

namespace canopy::sim {

struct TelemetryOptions {
  std::uint32_t domain_id = 0;
  std::string partition;  ///< The fleet's (the agents') partition; empty: none.
  /// "ip:port" of a `fastdds discovery` server (id 0) for a participant telemetry makes itself;
  /// empty: multicast discovery.
  std::string discovery_server;
  /// Metres; 0: one region, every listener hears every robot.
  double cell_size = 0;
  /// Metres a robot must be past a cell's edge before it counts as in the next cell, so a robot
  /// on an edge does not flap between two partitions.
  double hysteresis = 0.5;
  /// DDS Security for a participant telemetry makes itself (`canopy sim --secure`: the
  /// launcher's observer certificate, docs/security.md); empty: none.
  dds::ParticipantSecurity security = {};
  /// Whether a listener that hears every robot (the launcher's) reads reliably, so that no
  /// sample and no event it carries is missed. A robot's neighbourhood listener always reads
  /// best effort (docs/simulator.md, "Telemetry").
  bool reliable = true;
};

/// The one telemetry topic: "/sim_state".
std::string telemetryTopic();

/// A region cell, in units of cell_size from the origin.
struct TelemetryCell {
  int x = 0, y = 0;
  bool operator==(const TelemetryCell&) const = default;
};

/// The DDS partition of `cell` in the fleet partition `base`: "<base>/sim/<x>,<y>" (without
/// "<base>/" when base is empty), or "<base>/sim" without regions.
std::string telemetryPartition(const TelemetryOptions& options, const TelemetryCell& cell);

/// The cell a robot at (x, y) counts as in, coming from `current` (nullopt: the plain cell).
TelemetryCell telemetryCellAt(const TelemetryOptions& options, double x, double y,
                              std::optional<TelemetryCell> current = std::nullopt);

class TelemetryPublisher {
 public:
  /// Throws std::runtime_error when Fast DDS refuses.
  TelemetryPublisher(const TelemetryOptions& options, const std::string& robot);
  ~TelemetryPublisher();
  TelemetryPublisher(const TelemetryPublisher&) = delete;
  TelemetryPublisher& operator=(const TelemetryPublisher&) = delete;

  /// Thread-safe. Moves the publisher to the cell of the state's pose first.
  void publish(const RobotState& state);
  /// Readers currently matched (for tests and start-up waits).
  int matchedReaders() const;
  /// The cell it publishes in.
  TelemetryCell cell() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class TelemetryListener {
 public:
  using Callback = std::function<void(const RobotState&)>;
  /// Hears every robot (the launcher). `on_sample` runs on a Fast DDS thread, one sample at a
  /// time (the listener serialises its calls).
  TelemetryListener(const TelemetryOptions& options, Callback on_sample);
  /// Hears the robots in the cells around (x, y) (a robot); follow with listenAround().
  TelemetryListener(const TelemetryOptions& options, Callback on_sample, double x, double y);
  ~TelemetryListener();
  TelemetryListener(const TelemetryListener&) = delete;
  TelemetryListener& operator=(const TelemetryListener&) = delete;

  /// Moves the neighbourhood to the cells around (x, y); cheap when the cell did not change.
  /// Does nothing for a listener that hears every robot, or without regions.
  void listenAround(double x, double y);
  /// Writers currently matched.
  int matchedWriters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace canopy::sim
