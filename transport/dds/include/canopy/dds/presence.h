#pragma once

/// The presence topics (docs/agents.md): every agent announces the host it runs, its kind and
/// robot type, the digest of its bundle and the hash of every source the bundle was compiled
/// from, a random instance id and its start time — on its role's topic (planners or robots),
/// read by the other role, and on its host's topic, read by any other agent for the same host.
/// Robots never hear each other, so the beats grow with the number of robots, not its square.
/// The topics are keyed by host, reliable and transient-local, so an agent that joins late
/// sees everyone already there. Each agent
/// writes its sample again every quarter of the participant's lease; one not heard from for a
/// lease (killed, even by SIGKILL) is reported gone, one that exits cleanly at once. Agents use it
/// to refuse a second agent for the same host and robots whose bundle differs from the planner's.
/// Fast DDS headers stay in src/.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace canopy::dds {

class DdsParticipant;

struct PresenceSource {
  std::string path;
  std::string sha256;
  friend bool operator==(const PresenceSource&, const PresenceSource&) = default;
};

struct PresenceInfo {
  std::string host;
  std::string kind;  ///< "planner" or "robot".
  std::string robot_type;
  std::string digest;  ///< SHA-256 of the bundle's manifest.json.
  std::vector<PresenceSource> sources;
  std::uint64_t instance = 0;   ///< Random per agent process; tells two agents of one host apart.
  std::int64_t start_time = 0;  ///< Nanoseconds since the Unix epoch.
  std::uint32_t pid = 0;
  friend bool operator==(const PresenceInfo&, const PresenceInfo&) = default;
};

struct PresenceEvent {
  enum class Kind : std::uint8_t { Joined, Left };
  Kind kind = Kind::Joined;
  PresenceInfo info;
};

/// Announces `self` on the participant's domain, in `partition` (empty: the default one), and
/// reports the other agents. The partition is separate from the participant's own because an
/// agent's channels live in a partition of their bundle (docs/agents.md), while agents of every
/// bundle must see each other's presence to explain why they do not meet. Events come on a DDS
/// thread; the agent's own announcement is never reported.
class Presence {
 public:
  using Handler = std::function<void(const PresenceEvent&)>;
  /// Throws std::runtime_error if Fast DDS refuses an entity.
  Presence(DdsParticipant& participant, const std::string& partition, PresenceInfo self,
           Handler handler);
  ~Presence();
  Presence(const Presence&) = delete;
  Presence& operator=(const Presence&) = delete;

  const PresenceInfo& self() const { return self_; }
  /// Stops the beats and leaves the writers as they are: what a power cut does to a robot of a
  /// process that carries several (its peers report it gone a lease later, as for a killed
  /// process; deleting the writers would tell them at once, like a clean exit).
  void silence();
  /// Waits, up to `timeout`, until a reader of the other role has matched this agent's
  /// announcement and acknowledged it: an agent that refuses to run and exits at once would
  /// otherwise be gone before the peer it refused had heard of it, and the peer could not say why.
  void lingerUntilHeard(std::chrono::milliseconds timeout);
  /// The agents alive now that this one hears (robots for a planner, planners for a robot, and
  /// any other agent for its own host), other than this one.
  std::vector<PresenceInfo> live() const;

  struct Impl;

 private:
  PresenceInfo self_;
  std::unique_ptr<Impl> impl_;
};

/// A random, non-zero instance id.
std::uint64_t newInstanceId();

}  // namespace canopy::dds
