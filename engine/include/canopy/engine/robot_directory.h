#pragma once

/// Robots that join at run time: how a tree learns which robots of a type are alive, and how it
/// gets client endpoints for channels whose names are only known once a robot has appeared.
///
/// A `for each r: Type { ... }` node (NodeKind::ForEach) keeps one instance of its body per live
/// robot of `Type`. It reads the live set from a RobotSet and, for every robot that appears,
/// asks a ChannelFactory for a client endpoint per channel of the body, named with `~` replaced
/// by `/<robot>` (`~/go_to` -> `/t7/go_to`).
///
/// Threads. The producer side (RobotSet::add / remove / assign) may be called from any thread,
/// e.g. a DDS discovery or liveliness listener; it takes a mutex, bumps an atomic version and
/// calls the wake callbacks, so a waiting tick loop ticks at once. The consumer side
/// (changed(), take()) is the ticking thread's: changed() is one atomic load, so while the set
/// does not change the tick path takes no lock and allocates nothing; take() locks only after a
/// change and copies the names.
///
/// Who feeds it. In a process the agent owns one RobotDirectory, fills it from DDS (a robot is
/// live while its participant asserts liveliness; named robots of the type count too), passes
/// it and a ChannelFactory making DDS clients in TreeOptions. Tests use transport::InProcessFleet
/// (canopy/transport/in_process.h), which also provides the channels.
///
/// The robots' side: every robot of a type whose manifest entry has a tree (`types/<T>.tree`)
/// runs it, loaded with loadBundleForRobot(dir, T, name) — a robot that joins runs only that
/// tree, a named robot runs it beside its own hosts/<name>.tree — so the planner's instance for
/// robot `x` finds its servers at `/x/...`.
///
/// Lifetimes: the directory, its sets and the factory outlive every Tree that uses them;
/// endpoints a factory makes are owned by the tree and destroyed when the robot's instance is.

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "canopy/engine/remote_channel.h"

namespace canopy::engine {

/// The live robots of one type, as a set of names. Thread-safe; see the header comment.
class RobotSet {
 public:
  RobotSet() = default;
  RobotSet(const RobotSet&) = delete;
  RobotSet& operator=(const RobotSet&) = delete;

  // ---- producer side, any thread
  /// A robot joined (no effect when it is already in the set).
  void add(std::string_view name);
  /// A robot left (no effect when it is not in the set).
  void remove(std::string_view name);
  /// Replaces the whole set (e.g. from a discovery snapshot).
  void assign(std::vector<std::string> names);
  /// Called after every change, on the producing thread; the engine registers its tree's wake
  /// signal here. Returns an id for removeWakeCallback.
  std::uint64_t addWakeCallback(std::function<void()> wake);
  void removeWakeCallback(std::uint64_t id);

  // ---- consumer side, the ticking thread
  /// Bumped on every change; one atomic load.
  std::uint64_t version() const { return version_.load(std::memory_order_acquire); }
  /// Whether the set changed since `seen` (a version() or take() result). No lock.
  bool changed(std::uint64_t seen) const { return version() != seen; }
  /// Copies the names, sorted, into `out`; returns the version they belong to.
  std::uint64_t take(std::vector<std::string>& out) const;

 private:
  void changedLocked(std::unique_lock<std::mutex>& lock);
  mutable std::mutex mutex_;
  std::vector<std::string> names_;  ///< Sorted, unique.
  std::atomic<std::uint64_t> version_{0};
  std::map<std::uint64_t, std::function<void()>> wakes_;
  std::uint64_t next_wake_id_ = 1;
};

/// Every robot type's live set. Thread-safe; sets are created on first use and live as long as
/// the directory.
class RobotDirectory {
 public:
  RobotDirectory() = default;
  RobotDirectory(const RobotDirectory&) = delete;
  RobotDirectory& operator=(const RobotDirectory&) = delete;
  /// The live set of robot type `type` (created empty the first time).
  RobotSet& robots(std::string_view type);

 private:
  std::mutex mutex_;
  std::map<std::string, std::unique_ptr<RobotSet>, std::less<>> sets_;
};

/// Makes client endpoints for channels named at run time (`/<robot>/<topic>`). Called on the
/// ticking thread when a robot appears (not on the steady-state tick path). The DDS transport
/// implements it with DdsParticipant::makeClient.
class ChannelFactory {
 public:
  virtual ~ChannelFactory() = default;
  /// A client for channel `name` (e.g. "/t7/go_to"). Throws std::runtime_error when it cannot.
  virtual std::unique_ptr<ActionClientEndpoint> makeClient(const std::string& name) = 0;
};

}  // namespace canopy::engine
