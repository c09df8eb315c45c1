#pragma once

/// Telemetry over Fast DDS (the only place canopy::sim includes Fast DDS is telemetry.cpp):
/// every robot publishes RobotState on `/<robot>/sim_state`; robots listen to the others to see
/// them as moving obstacles, and the launcher listens to all of them to show progress and draw
/// trajectories. Reliable, volatile, keep last 16.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "canopy/sim/robot_state.h"

namespace canopy::sim {

struct TelemetryOptions {
  std::uint32_t domain_id = 0;
  std::string partition;  ///< Empty: the default partition.
};

/// The topic name for `robot`: "/<robot>/sim_state".
std::string telemetryTopic(const std::string& robot);

class TelemetryPublisher {
 public:
  /// Throws std::runtime_error when Fast DDS refuses.
  TelemetryPublisher(const TelemetryOptions& options, const std::string& robot);
  ~TelemetryPublisher();
  TelemetryPublisher(const TelemetryPublisher&) = delete;
  TelemetryPublisher& operator=(const TelemetryPublisher&) = delete;

  /// Thread-safe.
  void publish(const RobotState& state);
  /// Readers currently matched (for tests and start-up waits).
  int matchedReaders() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class TelemetryListener {
 public:
  using Callback = std::function<void(const RobotState&)>;
  /// Subscribes to each robot's topic; `on_sample` runs on a Fast DDS thread, one sample at a
  /// time (the listener serialises its calls).
  TelemetryListener(const TelemetryOptions& options, const std::vector<std::string>& robots,
                    Callback on_sample);
  ~TelemetryListener();
  TelemetryListener(const TelemetryListener&) = delete;
  TelemetryListener& operator=(const TelemetryListener&) = delete;

  /// Writers currently matched, over all robots.
  int matchedWriters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace canopy::sim
