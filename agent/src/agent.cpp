#include "canopy/agent/agent.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <poll.h>
#include <pthread.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "canopy/agent/bundle_identity.h"
#include "canopy/dds/fleet_security.h"
#include "canopy/dds/participant.h"
#include "canopy/dds/presence.h"
#include "canopy/dds/process_participant.h"
#include "canopy/engine/clock.h"
#include "canopy/engine/host_context.h"
#include "canopy/engine/registry.h"
#include "canopy/engine/robot_directory.h"
#include "canopy/engine/tick_loop.h"
#include "canopy/engine/transition_log.h"
#include "canopy/engine/tree.h"
#include "canopy/engine/tree_view.h"
#include "canopy/format/bundle.h"
#include "canopy/format/channel_names.h"
#include "shutdown_signal.h"
#include "supervised_client.h"
#include "tree_publisher.h"

namespace canopy::agent {

namespace {

using format::Duration;
using format::NodeStatus;

/// Refusals, bad bundles and bad options end the agent with this status.
constexpr int kExitRefused = 2;

/// How long deleting a stopped process's DDS entities may take before it exits without them.
constexpr std::chrono::seconds kTeardownLimit{3};

/// From here on the process exits with `code` within kTeardownLimit, whatever Fast DDS does.
/// Deleting a writer can deadlock inside Fast DDS 2.9 while remote endpoints come and go: the
/// writer's timer waits for the event thread, which waits for the discovery mutex, which a
/// receive thread holds while it waits for the endpoint list that the deletion holds
/// (eProsima/Fast-DDS#6193 and #6502, both open). A shared process at 100 robots met it at
/// about one stop in three; before, the launcher SIGKILLed it 5 s after SIGINT. Everything a
/// stop must leave has been written by then (HostAgent::shutdown).
void armTeardownWatchdog(int code, const std::string& label) {
  std::thread([code, label] {
    pthread_setname_np(pthread_self(), "canopy-teardown");
    std::this_thread::sleep_for(kTeardownLimit);
    fmt::print(stderr,
               "canopy-agent[{}]: Fast DDS did not finish deleting the endpoints within {} s (a "
               "deadlock of Fast DDS 2.9's, eProsima/Fast-DDS#6193); exiting without them: the "
               "trees were halted and the logs written\n",
               label, kTeardownLimit.count());
    std::fflush(stderr);
    std::fflush(stdout);
    std::_Exit(code);
  }).detach();
}

/// What the agent runs, read from the bundle before anything touches the network.
/// The bundle as the process read it once: every host of the process, and every new life of
/// one, runs from the same manifest, and the participant's partition is its digest.
struct ProcessBundle {
  format::BundleManifest manifest;
  std::string digest;
};

struct HostPlan {
  std::string kind;
  std::string robot_type;
  std::optional<format::TreeSpec> tree;  ///< None for a robot that serves no channel.
  std::shared_ptr<const ProcessBundle> bundle;
};

/// The endpoints of the tree's channels, owned here and lent to the tree.
struct Endpoints {
  std::vector<std::unique_ptr<dds::DdsActionClient>> clients;
  std::vector<std::unique_ptr<SupervisedClient>>
      supervised;  ///< One per client, what the tree uses.
  std::vector<std::unique_ptr<dds::DdsActionServer>> servers;
  engine::ChannelDirectory directory;
};

class Process;

/// One host of the process: its plan, context, endpoints, tree, transition log and presence.
/// A robot's tree joins the process's TickGroup once a planner of its bundle has been seen.
class HostAgent {
 public:
  HostAgent(Process& process, std::string host, HostPlan plan);
  ~HostAgent();
  HostAgent(const HostAgent&) = delete;
  HostAgent& operator=(const HostAgent&) = delete;

  const std::string& name() const { return host_; }
  const HostPlan& plan() const { return plan_; }
  bool isPlanner() const { return plan_.kind == "planner"; }
  /// Makes its endpoints, tree and transition log (`log`, empty: none) with `settings` over the
  /// process's, then announces it. Throws.
  void start(const std::string& log,
             const std::map<std::string, std::string, std::less<>>& settings);
  /// A power cut (`off HOST` on a --power-control process): the tree is no longer ticked and
  /// writes nothing, the beats stop, the host's plugins are told (HostContext::powered). The
  /// host stays as it is until it is switched on again or the process ends, so its peers find
  /// it gone after a lease, as they would a robot that lost power.
  void powerOff();
  bool poweredOff() const { return powered_ && !powered_->load(); }
  /// A clean stop: halting sends CANCEL for every running client goal and makes a server report
  /// its goal as failed; the endpoints write at once, before the participant goes. A refused
  /// host then stays until the other side has heard it, so that it can log why.
  void shutdown(bool refused);

 private:
  template <class... Args>
  void error(fmt::format_string<Args...> format, Args&&... args);
  template <class... Args>
  void note(fmt::format_string<Args...> format, Args&&... args);

  dds::PresenceInfo announcement() const;
  Endpoints makeEndpoints(const format::TreeSpec& spec);
  void onPresence(const dds::PresenceEvent& event);
  void onPeerJoined(const dds::PresenceInfo& peer);
  void onPeerLeft(const dds::PresenceInfo& peer);
  /// Puts the tree in the process's TickGroup (once: when the gate opens).
  void startTicking();
  /// A planner: prints the `matched` line once every client's server is matched.
  void watchClientsMatched();

  Process& process_;
  const AgentOptions& o_;
  std::string host_;
  HostPlan plan_;
  engine::HostContext context_;
  std::shared_ptr<std::atomic<bool>> powered_;
  /// The live robots of every type, for the planner's `for each` nodes; fed from presence.
  /// Before the tree, which holds wake-up callbacks in it.
  engine::RobotDirectory robots_;
  Endpoints endpoints_;
  /// A planner's watch for its clients' servers: once each one's server is matched it prints
  /// `canopy-agent: matched host=tpu channels=N` (canopy sim starts the clocks then). Joined
  /// before the endpoints go.
  std::jthread matched_watch_;
  std::unique_ptr<engine::ChannelFactory> factory_;
  std::unique_ptr<engine::Tree> tree_;
  std::unique_ptr<engine::TransitionLog> log_;
  std::unique_ptr<engine::TreeView> view_;
  std::unique_ptr<TreePublisher> tree_publisher_;  ///< --publish-tree; forwards to view_.
  /// This host's announcement; set before presence starts, read by its handler.
  dds::PresenceInfo self_;
  std::unique_ptr<dds::Presence> presence_;

  std::mutex mutex_;
  bool ticking_ = false;  // guarded by mutex_, like the three below
  std::optional<engine::TickGroup::Id> in_group_;
  /// The instance of each peer host this host works with (the first live one of its bundle).
  std::map<std::string, std::uint64_t> members_;
  /// The tree's client endpoints, failed when their server's host leaves.
  std::vector<SupervisedClient*> supervised_;
};

/// The process: options, clock, plugins, signals, the one DDS participant and the one TickGroup
/// that every host of it shares, and the power switches of --power-control.
class Process {
 public:
  explicit Process(const AgentOptions& options)
      : o_(options),
        label_(fmt::format("{}", fmt::join(options.hostNames(), ","))),
        clock_(options.speed),
        group_(clock_) {
    // With --start-on-stdin the clock stands at 0 until an `epoch` line starts it.
    if (!options.start_on_stdin) {
      clock_.start(options.epoch ? std::chrono::steady_clock::time_point(
                                       std::chrono::nanoseconds(*options.epoch))
                                 : std::chrono::steady_clock::now());
    }
  }
  ~Process() {
    if (stop_event_ >= 0) ::close(stop_event_);
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;
  int run();

  const AgentOptions& options() const { return o_; }
  engine::ScaledClock& clock() { return clock_; }
  engine::TickGroup& group() { return group_; }
  dds::DdsParticipant& participant() { return *participant_; }
  const dds::ParticipantSecurity& security() const { return security_; }
  const std::string& label() const { return label_; }
  /// Ends run() with `code` (the first one given wins); any thread.
  void requestStop(int code);

  template <class... Args>
  void error(fmt::format_string<Args...> format, Args&&... args) {
    fmt::print(stderr, "canopy-agent[{}]: {}\n", label_,
               fmt::format(format, std::forward<Args>(args)...));
    std::fflush(stderr);
  }

 private:
  dds::ParticipantOptions participantOptions() const;
  /// `--secure DIR`: the host's security files, checked (security/startup_check.h). Throws
  /// with the refusal's reason.
  dds::ParticipantSecurity checkedSecurity() const;
  /// Reads control lines from stdin until stopped or the pipe closes (--power-control,
  /// --start-on-stdin).
  void readControlLines();
  void controlLine(const std::string& line);
  void powerSwitch(const std::string& line);
  /// Ends readControlLines.
  void wakeControl();

  const AgentOptions& o_;
  std::string label_;
  std::shared_ptr<const ProcessBundle> bundle_;  ///< Read once, in run().
  engine::ScaledClock clock_;
  engine::TickGroup group_;
  dds::ParticipantSecurity security_;
  std::shared_ptr<dds::DdsParticipant> participant_;

  std::mutex stop_mutex_;
  std::optional<int> stop_code_;                   // guarded by stop_mutex_
  std::mutex hosts_mutex_;                         ///< Held while a power switch replaces a host.
  std::vector<std::unique_ptr<HostAgent>> hosts_;  // guarded by hosts_mutex_
  std::atomic<bool> stopping_{false};
  /// Written by requestStop: the control line reader blocks on it and stdin, not on a timer.
  int stop_event_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
};

template <class... Args>
void HostAgent::error(fmt::format_string<Args...> format, Args&&... args) {
  fmt::print(stderr, "canopy-agent[{}]: {}\n", host_,
             fmt::format(format, std::forward<Args>(args)...));
  std::fflush(stderr);
}

template <class... Args>
void HostAgent::note(fmt::format_string<Args...> format, Args&&... args) {
  if (!o_.quiet) error(format, std::forward<Args>(args)...);
}

std::shared_ptr<const ProcessBundle> loadProcessBundle(const AgentOptions& o) {
  auto bundle = std::make_shared<ProcessBundle>();
  bundle->manifest = format::loadManifest(o.bundle_dir);
  bundle->digest = bundleDigest(o.bundle_dir);
  return bundle;
}

HostPlan loadPlan(const AgentOptions& o, std::shared_ptr<const ProcessBundle> bundle,
                  const std::string& name) {
  HostPlan plan;
  plan.bundle = std::move(bundle);
  const format::BundleManifest& manifest = plan.bundle->manifest;
  if (!o.hosts.empty()) {
    const format::BundleHost* host = nullptr;
    std::string names;
    for (const auto& h : manifest.hosts) {
      if (h.name == name) host = &h;
      names += (names.empty() ? "" : ", ") + h.name;
    }
    if (!host) {
      throw OptionError(
          fmt::format("the bundle {} has no host `{}` (its hosts: {})", o.bundle_dir, name, names));
    }
    plan.kind = host->kind;
    plan.robot_type = host->robot_type;
    if (!host->tree.empty()) plan.tree = format::loadBundle(o.bundle_dir, name).tree;
    return plan;
  }
  const format::BundleRobotType* type = nullptr;
  for (const auto& t : manifest.robot_types) {
    if (t.name == o.robot_type) type = &t;
  }
  if (!type) {
    throw OptionError(
        fmt::format("the bundle {} has no robot type `{}`", o.bundle_dir, o.robot_type));
  }
  if (!type->open) {
    throw OptionError(fmt::format(
        "robot type `{}` is not open: only its named robots run (`robot *: {}` lets others join)",
        o.robot_type, o.robot_type));
  }
  for (const auto& h : manifest.hosts) {
    if (h.name == name) {
      throw OptionError(
          fmt::format("`{}` is a named host of the bundle: run it with --host {}", name, name));
    }
  }
  plan.kind = "robot";
  plan.robot_type = o.robot_type;
  if (!type->tree.empty()) {
    plan.tree = format::loadBundleForRobot(o.bundle_dir, o.robot_type, name).tree;
  }
  return plan;
}

HostAgent::HostAgent(Process& process, std::string host, HostPlan plan)
    : process_(process),
      o_(process.options()),
      host_(std::move(host)),
      plan_(std::move(plan)),
      powered_(std::make_shared<std::atomic<bool>>(true)) {}

HostAgent::~HostAgent() {
  if (matched_watch_.joinable()) {
    matched_watch_.request_stop();
    matched_watch_.join();
  }
  // Presence first: its handler uses everything below (and may put the tree in the group).
  presence_.reset();
  if (in_group_) process_.group().remove(*in_group_);
  if (tree_) {
    if (view_) view_->flush();
    tree_->setObserver(nullptr);
    tree_->setTransitionLog(nullptr);
  }
}

dds::PresenceInfo HostAgent::announcement() const {
  dds::PresenceInfo self;
  self.host = host_;
  self.kind = plan_.kind;
  self.robot_type = plan_.robot_type;
  self.digest = plan_.bundle->digest;
  for (const auto& s : plan_.bundle->manifest.sources) self.sources.push_back({s.path, s.sha256});
  self.instance = dds::newInstanceId();
  self.start_time = std::chrono::duration_cast<std::chrono::nanoseconds>(
                        std::chrono::system_clock::now().time_since_epoch())
                        .count();
  self.pid = static_cast<std::uint32_t>(getpid());
  return self;
}

dds::ParticipantOptions Process::participantOptions() const {
  dds::ParticipantOptions p;
  p.domain_id = o_.domain;
  p.partition = channelPartition(o_.partition, bundle_->digest);
  p.transport = o_.transport == "shm" ? dds::Transport::SharedMemory : dds::Transport::UdpV4;
  p.liveliness_lease = o_.lease;
  p.discovery_server = o_.discovery_server;
  p.name = "canopy-agent/" + label_;
  p.security = security_;
  p.network = o_.network;
  p.network.bursts = o_.network_bursts;
  return p;
}

dds::ParticipantSecurity Process::checkedSecurity() const {
  // One participant, one identity: a secured process runs one host (validate()).
  const std::string& host = o_.hostNames().front();
  return dds::hostSecurity(o_.secure, o_.bundle_dir, host, o_.robot_type);
}
/// What both ends of `channel` agree on: the bundle's digest and the manifest's field types.
dds::ChannelContract contractOf(const format::BundleChannel& channel, std::string_view digest) {
  dds::ChannelContract contract;
  contract.bundle_digest = std::stoull(std::string(digest.substr(0, 16)), nullptr, 16);
  for (const auto& f : channel.command) contract.command.push_back(f.type);
  for (const auto& f : channel.state) contract.state.push_back(f.type);
  return contract;
}

/// Client endpoints for the channels a `for each` body names when a robot of an open type
/// appears: `/t7/work` is the manifest's `~/work` for robot t7.
class DdsChannelFactory final : public engine::ChannelFactory {
 public:
  DdsChannelFactory(dds::DdsParticipant& participant, const HostPlan& plan)
      : participant_(participant), plan_(plan) {}
  std::unique_ptr<engine::ActionClientEndpoint> makeClient(const std::string& name) override {
    for (const auto& c : plan_.bundle->manifest.channels) {
      if (!c.name.starts_with('~') || !name.ends_with(c.name.substr(1))) continue;
      const std::string robot = name.substr(1, name.size() - c.name.size());
      if (format::robotChannelName(c.name, robot) != name) continue;
      return participant_.makeClient(name, {}, contractOf(c, plan_.bundle->digest));
    }
    throw std::runtime_error(fmt::format("channel {} is not in the manifest", name));
  }

 private:
  dds::DdsParticipant& participant_;
  const HostPlan& plan_;
};

Endpoints HostAgent::makeEndpoints(const format::TreeSpec& spec) {
  dds::DdsParticipant& participant = process_.participant();
  Endpoints e;
  for (const auto& channel : spec.channels) {
    // A `for each` body's channels are made per robot, by the DdsChannelFactory.
    if (channel.name.starts_with('~')) continue;
    // The manifest names an open type's channels `~/...`; this robot's are `/<name>/...`.
    const format::BundleChannel* entry = nullptr;
    for (const auto& c : plan_.bundle->manifest.channels) {
      if (format::robotChannelName(c.name, host_) == channel.name) entry = &c;
    }
    if (!entry) throw OptionError(fmt::format("channel {} is not in the manifest", channel.name));
    const auto contract = contractOf(*entry, plan_.bundle->digest);
    if (channel.role == format::ChannelRole::Client) {
      e.clients.push_back(participant.makeClient(channel.name, {}, contract));
      e.supervised.push_back(std::make_unique<SupervisedClient>(*e.clients.back(), entry->server));
      e.directory.addClient(channel.name, *e.supervised.back());
    } else {
      e.servers.push_back(participant.makeServer(channel.name, contract));
      e.directory.addServer(channel.name, *e.servers.back());
    }
  }
  return e;
}

void HostAgent::onPresence(const dds::PresenceEvent& event) {
  const auto& peer = event.info;
  if (event.kind == dds::PresenceEvent::Kind::Joined) {
    onPeerJoined(peer);
  } else if (peer.host != host_ && (isPlanner() || peer.kind == "planner")) {
    onPeerLeft(peer);
  }
}

void HostAgent::onPeerLeft(const dds::PresenceInfo& peer) {
  std::vector<SupervisedClient*> lost;
  {
    std::lock_guard lock(mutex_);
    const auto it = members_.find(peer.host);
    // A refused agent (a duplicate, a stale bundle) leaving is no news.
    if (it == members_.end() || it->second != peer.instance) return;
    members_.erase(it);
    for (auto* client : supervised_) {
      if (client->serverHost() == peer.host) lost.push_back(client);
    }
  }
  note("{} {} left", peer.kind, peer.host);
  for (auto* client : lost) client->serverLeft();
  if (peer.kind == "robot") robots_.robots(peer.robot_type).remove(peer.host);
}

void HostAgent::onPeerJoined(const dds::PresenceInfo& peer) {
  const dds::PresenceInfo& self = self_;
  if (peer.host == host_) {
    // The older agent keeps the name; ties (same nanosecond) go by instance id.
    const bool peer_is_older =
        std::pair(peer.start_time, peer.instance) < std::pair(self.start_time, self.instance);
    if (peer_is_older) {
      error(
          "refused: host `{}` is already run by another live agent (pid {}, instance {:016x}); "
          "stop it first or choose another name",
          host_, peer.pid, peer.instance);
      process_.requestStop(kExitRefused);
    } else {
      error(
          "a second agent for host `{}` appeared (pid {}, instance {:016x}); it is refused, "
          "this one keeps running",
          host_, peer.pid, peer.instance);
    }
    return;
  }
  const bool compatible = peer.digest == plan_.bundle->digest;
  if (!isPlanner() && peer.kind == "planner") {
    if (!compatible) {
      error("refused: this robot's bundle differs from planner {}'s: {}", peer.host,
            describeMismatch(self, peer));
      process_.requestStop(kExitRefused);
      return;
    }
    note("planner {} found", peer.host);
    {
      std::lock_guard lock(mutex_);
      members_[peer.host] = peer.instance;
    }
    startTicking();
  } else if (isPlanner() && peer.kind == "robot") {
    if (!compatible) {
      error("refusing robot {} (pid {}): its bundle differs from this planner's: {}", peer.host,
            peer.pid, describeMismatch(self, peer));
    } else {
      note("robot {} joined (pid {})", peer.host, peer.pid);
      {
        std::lock_guard lock(mutex_);
        members_.try_emplace(peer.host, peer.instance);
      }
      robots_.robots(peer.robot_type).add(peer.host);
    }
  }
}

void HostAgent::startTicking() {
  std::lock_guard lock(mutex_);
  if (ticking_ || !tree_ || !powered_->load()) return;
  ticking_ = true;
  engine::TickGroup::Finished finished;
  if (isPlanner()) {
    finished = [this](NodeStatus status) {
      note("done: the root returned {}", format::toString(status));
      process_.requestStop(status == NodeStatus::Success ? 0 : 1);
      return false;
    };
  } else {
    // A robot runs until signalled: its root finished (a server failed), so it starts again at
    // the next period rather than at once.
    finished = [](NodeStatus) { return true; };
  }
  in_group_ = process_.group().add(*tree_, o_.tick, std::move(finished));
}

void HostAgent::start(const std::string& log,
                      const std::map<std::string, std::string, std::less<>>& settings) {
  context_.host = host_;
  context_.kind = plan_.kind;
  context_.robot_type = plan_.robot_type;
  context_.domain_id = o_.domain;
  context_.partition = o_.partition;
  context_.clock = &process_.clock();
  context_.settings = o_.settings;
  for (const auto& [key, value] : settings) context_.settings[key] = value;
  context_.powered = powered_;
  if (plan_.tree) {
    endpoints_ = makeEndpoints(*plan_.tree);
    factory_ = std::make_unique<DdsChannelFactory>(process_.participant(), plan_);
    engine::TreeOptions options;
    options.clock = &process_.clock();
    options.channels = &endpoints_.directory;
    options.robots = &robots_;
    options.channel_factory = factory_.get();
    options.host = &context_;
    options.on_diagnostic = [this](const engine::RuntimeDiagnostic& d) {
      error("{}: {}", d.path, d.message);
    };
    tree_ = std::make_unique<engine::Tree>(*plan_.tree, std::move(options));
    if (!log.empty()) {
      log_ = std::make_unique<engine::TransitionLog>(log, *tree_);
      tree_->setTransitionLog(log_.get());
    }
    if (o_.view) {
      view_ = std::make_unique<engine::TreeView>(*tree_, stdout, isatty(STDOUT_FILENO) != 0);
      tree_->setObserver(view_.get());
    }
    if (o_.publish_tree) {  // tree_publisher.h, for canopy monitor
      try {
        tree_publisher_ = std::make_unique<TreePublisher>(process_.participant(), *tree_,
                                                          process_.clock(), view_.get());
        tree_->setObserver(tree_publisher_.get());
      } catch (const std::exception& e) {
        note("no tree telemetry: {}", e.what());
      }
    }
    std::lock_guard lock(mutex_);
    for (auto& client : endpoints_.supervised) supervised_.push_back(client.get());
  }
  self_ = announcement();
  presence_ =
      std::make_unique<dds::Presence>(process_.participant(), o_.partition, self_,
                                      [this](const dds::PresenceEvent& e) { onPresence(e); });
  fmt::print("canopy-agent: ready host={}\n", host_);
  std::fflush(stdout);
  // A planner ticks at once; a robot once it has seen a planner of its bundle.
  if (isPlanner()) {
    startTicking();
    watchClientsMatched();
  }
}

void HostAgent::watchClientsMatched() {
  std::vector<dds::DdsActionClient*> clients;
  for (const auto& c : endpoints_.clients) clients.push_back(c.get());
  matched_watch_ = std::jthread([this, clients](const std::stop_token& stop) {
    for (dds::DdsActionClient* client : clients) {
      while (!client->waitForServer(std::chrono::milliseconds(100))) {
        if (stop.stop_requested()) return;
      }
    }
    fmt::print("canopy-agent: matched host={} channels={}\n", host_, clients.size());
    std::fflush(stdout);
  });
}

void HostAgent::powerOff() {
  powered_->store(false);
  std::optional<engine::TickGroup::Id> id;
  {
    std::lock_guard lock(mutex_);
    id = std::exchange(in_group_, std::nullopt);
  }
  if (id) process_.group().remove(*id);  // after this, no tick of it runs
  if (presence_) presence_->silence();
  if (log_) log_->flush();
  // Its tree telemetry stops too (after one last sample), or a monitor would see it alive.
  if (tree_publisher_) {
    tree_->setObserver(view_.get());
    tree_publisher_.reset();
  }
  fmt::print("canopy-agent: off host={}\n", host_);
  std::fflush(stdout);
}

void HostAgent::shutdown(bool refused) {
  if (poweredOff()) return;  // a switched-off robot says nothing more
  if (tree_) {
    tree_->halt();
    if (view_) view_->flush();
  }
  if (log_) log_->flush();  // the halt's transitions, before any DDS entity goes
  if (refused && presence_) presence_->lingerUntilHeard(std::chrono::seconds(2));
}

void Process::requestStop(int code) {
  {
    std::lock_guard lock(stop_mutex_);
    if (!stop_code_) stop_code_ = code;
  }
  stopping_ = true;
  group_.stop();
  wakeControl();
}

void Process::wakeControl() {
  const std::uint64_t one = 1;
  if (stop_event_ >= 0) (void)!::write(stop_event_, &one, sizeof one);
}

void Process::controlLine(const std::string& line) {
  std::istringstream words(line);
  std::string verb;
  words >> verb;
  if (verb.empty()) return;
  if (verb == "epoch") {
    // `epoch NS`: the clock's origin, CLOCK_MONOTONIC nanoseconds (--start-on-stdin).
    std::int64_t origin = 0;
    std::string rest;
    if (!o_.start_on_stdin || !(words >> origin) || (words >> rest)) {
      error("control: `{}`: `epoch NS` starts the clock of an agent run with --start-on-stdin",
            line);
    } else if (!clock_.start(
                   std::chrono::steady_clock::time_point(std::chrono::nanoseconds(origin)))) {
      error("control: `{}`: the clock has started already", line);
    }
    return;
  }
  if (!o_.power_control) {
    error("control: `{}`: power switches and network bursts need --power-control", line);
    return;
  }
  powerSwitch(line);
}

void Process::powerSwitch(const std::string& line) {
  std::istringstream words(line);
  std::string verb;
  std::string host;
  words >> verb >> host;
  if (verb.empty()) return;
  if (verb == "network") {
    // `network loss=N%`: a loss burst on this process's participant, or its end (0%).
    try {
      const dds::NetworkProfile burst = loadNetworkProfile("power control: network", host);
      participant_->setBurstLoss(burst.loss);
      if (!o_.quiet) error("network: {}% of the messages sent are lost", burst.loss);
    } catch (const std::exception& e) {
      error("power control: `{}`: {}", line, e.what());
    }
    return;
  }
  std::string log;
  std::map<std::string, std::string, std::less<>> settings;
  for (std::string word; words >> word;) {
    std::string value;
    if ((word != "--set" && word != "--log") || !(words >> value)) {
      error("power control: `{}` is not `off HOST` or `on HOST [--set K=V]... [--log FILE]`", line);
      return;
    }
    try {
      if (word == "--log") log = value;
      if (word == "--set") addSetting(value, settings);
    } catch (const std::exception& e) {
      error("power control: {}", e.what());
      return;
    }
  }
  std::lock_guard lock(hosts_mutex_);
  const auto it =
      std::find_if(hosts_.begin(), hosts_.end(), [&](const auto& h) { return h->name() == host; });
  if (it == hosts_.end() || (*it)->isPlanner() || (verb != "off" && verb != "on")) {
    error("power control: `{}`: not `off`, `on` or `network`, and a robot of this process", line);
    return;
  }
  if (verb == "off") {
    if (!(*it)->poweredOff()) (*it)->powerOff();
    return;
  }
  if (!(*it)->poweredOff()) {
    error("power control: {} is on", host);
    return;
  }
  // Switched on again: a new life with a new instance id. The old one goes first, or the new
  // presence would hear the old one's last announcement and take it for a second agent.
  it->reset();
  try {
    auto fresh = std::make_unique<HostAgent>(*this, host, loadPlan(o_, bundle_, host));
    fresh->start(log.empty() ? o_.logFor(host) : log, settings);
    *it = std::move(fresh);
  } catch (const std::exception& e) {
    error("cannot switch {} on: {}", host, e.what());
    hosts_.erase(it);
  }
}

void Process::readControlLines() {
  std::string pending;
  char buffer[4096];
  while (!stopping_) {
    pollfd fds[] = {{STDIN_FILENO, POLLIN, 0}, {stop_event_, POLLIN, 0}};
    if (::poll(fds, stop_event_ >= 0 ? 2 : 1, stop_event_ >= 0 ? -1 : 100) <= 0) continue;
    if (fds[1].revents != 0) return;
    if (fds[0].revents == 0) continue;
    const ssize_t n = ::read(STDIN_FILENO, buffer, sizeof buffer);
    if (n <= 0) return;  // the launcher closed the pipe
    pending.append(buffer, static_cast<std::size_t>(n));
    for (auto eol = pending.find('\n'); eol != std::string::npos; eol = pending.find('\n')) {
      controlLine(pending.substr(0, eol));
      pending.erase(0, eol + 1);
    }
  }
}

int Process::run() {
  try {
    validate(o_);
  } catch (const std::exception& e) {
    error("{}", e.what());
    return kExitRefused;
  }
  std::vector<std::unique_ptr<HostAgent>> hosts;
  try {
    bundle_ = loadProcessBundle(o_);
    for (const std::string& name : o_.hostNames()) {
      hosts.push_back(std::make_unique<HostAgent>(*this, name, loadPlan(o_, bundle_, name)));
    }
    if (hosts.size() > 1 &&
        std::any_of(hosts.begin(), hosts.end(), [](const auto& h) { return h->isPlanner(); })) {
      throw OptionError("the planner runs in a process of its own: give it --host alone");
    }
  } catch (const std::exception& e) {
    error("{}", e.what());
    return kExitRefused;
  }
  if (!o_.secure.empty()) {
    try {
      security_ = checkedSecurity();
    } catch (const std::exception& e) {
      error("refused: {}", e.what());
      return kExitRefused;
    }
  }
  // The process's own context, for plugins that read it rather than their tree's: its one host.
  if (hosts.size() == 1) {
    engine::HostContext context;
    context.host = hosts.front()->name();
    context.kind = hosts.front()->plan().kind;
    context.robot_type = hosts.front()->plan().robot_type;
    context.domain_id = o_.domain;
    context.partition = o_.partition;
    context.clock = &clock_;
    context.settings = o_.settings;
    engine::setHostContext(std::move(context));
  }
  try {
    for (const auto& plugin : o_.plugins) engine::NodeRegistry::global().loadPlugin(plugin);
  } catch (const std::exception& e) {
    error("cannot load plugin: {}", e.what());
    return kExitRefused;
  }

  ShutdownSignal signals([this](int signal) {
    if (!o_.quiet) error("{}: cancelling running goals and shutting down", strsignal(signal));
    requestStop(0);
  });
  try {
    participant_ = std::make_shared<dds::DdsParticipant>(participantOptions());
    // Plugins put their own topics on it (canopy/dds/process_participant.h) until the trees are
    // gone: `shared` is destroyed after the hosts.
    struct SharedParticipant {
      explicit SharedParticipant(std::shared_ptr<dds::DdsParticipant> p) {
        dds::setProcessParticipant(std::move(p));
      }
      ~SharedParticipant() { dds::setProcessParticipant(nullptr); }
      SharedParticipant(const SharedParticipant&) = delete;
      SharedParticipant& operator=(const SharedParticipant&) = delete;
    } shared(participant_);
    for (auto& host : hosts) host->start(o_.logFor(host->name()), {});
    if (hosts.size() > 1) {
      fmt::print("canopy-agent: ready hosts={}\n", label_);
      std::fflush(stdout);
    }
    {
      std::lock_guard lock(hosts_mutex_);
      hosts_ = std::move(hosts);
    }
    std::thread control;
    if (o_.power_control || o_.start_on_stdin) {
      control = std::thread([this] {
        pthread_setname_np(pthread_self(), "canopy-control");
        readControlLines();
      });
    }
    group_.run();
    stopping_ = true;
    wakeControl();
    if (control.joinable()) control.join();
    int code = 0;
    {
      std::lock_guard lock(stop_mutex_);
      code = stop_code_.value_or(0);
    }
    // The group's thread has returned: nothing ticks while the trees halt.
    for (auto& host : hosts_) host->shutdown(code == kExitRefused);
    std::fflush(stdout);
    armTeardownWatchdog(code, label_);
    hosts_.clear();
    return code;
  } catch (const std::exception& e) {
    stopping_ = true;
    hosts_.clear();
    hosts.clear();
    error("{}", e.what());
    return kExitRefused;
  }
}

}  // namespace

int runAgent(const AgentOptions& options) {
  return Process(options).run();
}

}  // namespace canopy::agent
