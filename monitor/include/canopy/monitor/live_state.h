#pragma once

/// What a running fleet looks like to the page (docs/monitor.md, "state"): every host's node
/// statuses from tree telemetry, every robot's pose, goal and battery from the simulator's
/// telemetry, each channel's latest command, state and status, and the event log (hosts joining
/// and leaving, goals reached and the simulator's other events, recoveries starting, goals
/// failing or being rejected), each ForEach instance's statuses per robot, the blackboard's
/// values, and the nodes that finished between two samples. Fed from DDS threads (LiveFleet), read
/// by the publishing thread; every member is thread-safe. Plain data in, JSON out: tests feed it
/// directly.

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "canopy/dds/channel_observer.h"
#include "canopy/dds/tree_telemetry.h"
#include "canopy/monitor/fleet_description.h"
#include "canopy/sim/robot_state.h"

namespace canopy::monitor {

class LiveState {
 public:
  using Clock = std::chrono::steady_clock;

  /// `host_timeout`: a host whose tree telemetry has been silent this long has left (agents
  /// repeat their last sample every second).
  explicit LiveState(const FleetDescription& fleet,
                     std::chrono::milliseconds host_timeout = std::chrono::milliseconds(3500));

  void addTree(const dds::TreeStatusSample& sample, Clock::time_point now = Clock::now());
  void addRobot(const sim::RobotState& state);
  void addChannel(const dds::ChannelSample& sample);
  /// Hosts silent for longer than the timeout leave.
  void expire(Clock::time_point now = Clock::now());

  /// The "state" message. Clears changed().
  nlohmann::json state();
  /// Whether anything arrived since the last state().
  bool changed() const;
  std::uint64_t eventCount() const;

 private:
  /// One robot's instance of a ForEach body, as the report's state has it: letters for every
  /// node of the host's tree, the body's at their own indices, IDLE elsewhere.
  struct InstanceState {
    std::string status;
    std::string finished;  ///< Since the last state(); empty when none.
  };
  struct HostState {
    std::string status;  ///< One letter per node; empty until the first sample.
    /// Nodes that finished unseen (dds::TreeStatusSample::finished) in the samples since the
    /// last state(), the newest letter kept; empty when none.
    std::string finished;
    std::map<std::pair<std::uint32_t, std::string>, InstanceState> instances;
    std::vector<std::string> values;      ///< One per slot; empty until a sample has them.
    std::vector<std::string> slot_names;  ///< The bundle tree's blackboard.
    std::vector<std::uint32_t> ends;      ///< Each node's end (one past its last descendant).
    bool alive = false;
    Clock::time_point heard;
    std::uint64_t seq = 0;
    std::int64_t time_ns = 0;
    std::uint64_t transitions = 0;              ///< Heard of in samples (a lost sample's are not).
    std::vector<std::uint32_t> recovery_nodes;  ///< Nodes whose start is a recovery.
    std::vector<std::string> recovery_kinds;
    std::size_t nodes = 0;  ///< The bundle tree's size.
  };
  struct ChannelState {
    nlohmann::json command = nullptr;
    nlohmann::json state = nullptr;
    std::string status;
    std::uint64_t goal_id = 0;
    std::vector<std::string> command_fields, state_fields;
  };
  void event(double t, const std::string& robot, std::string text);
  double now() const;  ///< Simulated seconds: the newest time any sample carried.
  /// Folds `next` (empty, or one character per node) into `into`; the newer letter wins.
  static void mergeFinished(std::string& into, const std::string& next);
  /// A body's letters (from a ForEach instance's sample) in a whole tree's letters.
  static std::string wholeTree(std::size_t nodes, std::uint32_t first, const std::string& body,
                               char filler);
  static nlohmann::json treeJson(const HostState& h);
  static nlohmann::json namedValues(const std::vector<std::string>& fields,
                                    const std::vector<format::Value>& values);

  mutable std::mutex mutex_;
  std::map<std::string, HostState> hosts_;
  std::map<std::string, sim::RobotState> robots_;
  std::map<std::string, std::uint32_t> robot_events_;  ///< The last event_seq seen per robot.
  std::map<std::string, ChannelState> channels_;
  std::deque<nlohmann::json> events_;
  std::uint64_t event_seq_ = 0;
  std::int64_t time_ns_ = 0;
  bool changed_ = true;
  std::chrono::milliseconds host_timeout_;
};

}  // namespace canopy::monitor
