#pragma once

/// A finished run's report folder (`canopy sim` or `canopy test`, sim_launcher/simulation.h) as
/// the page shows it: the fleet (the bundle's trees, the world's map, the goals and docks) with
/// every robot's trajectory and the event log, and the fleet's state at any moment. The trees'
/// state at time t is TraceSet::stateAt, the very function `canopy trace --at t` prints, so the
/// page and the command cannot disagree.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "canopy/engine/transition_log.h"
#include "canopy/monitor/fleet_description.h"

namespace canopy::monitor {

class ReportView {
 public:
  /// Reads DIR/summary.json, DIR/bundle, the world it names, and DIR/*.trace. Throws
  /// std::runtime_error naming the file when the folder is not a run report.
  explicit ReportView(const std::string& dir);

  /// The "fleet" message (docs/monitor.md) with "mode": "report", the run's length, every
  /// robot's trajectory and the events.
  const nlohmann::json& fleet() const { return fleet_; }
  /// The "state" message at `time`: each host's node statuses (one letter per node, I R S F K),
  /// its ForEach instances started by then, each robot's pose, and the events up to then.
  nlohmann::json stateAt(format::Duration time) const;
  /// Problems that left something out (a world that does not read, a log of another tree).
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  /// One life of a host: a TraceSet host (one transition log file).
  struct Life {
    int trace_host = 0;
    format::Duration first{0};  ///< Its first record's time.
  };
  std::string letters(const std::vector<format::NodeStatus>& state) const;
  nlohmann::json treeStateAt(const std::string& host, format::Duration time) const;

  engine::TraceSet traces_;
  std::vector<std::pair<std::string, std::vector<Life>>> lives_;  ///< By host name.
  nlohmann::json summary_;
  nlohmann::json fleet_;
  std::vector<std::string> warnings_;
};

}  // namespace canopy::monitor
