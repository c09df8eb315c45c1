#include "canopy/agent/agent.h"

#include <fmt/format.h>
#include <unistd.h>

#include <condition_variable>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <optional>

#include "canopy/agent/bundle_identity.h"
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
#include "canopy/security/startup_check.h"
#include "shutdown_signal.h"
#include "supervised_client.h"
#include "tree_publisher.h"

namespace canopy::agent {

namespace {

using format::Duration;
using format::NodeStatus;

/// Refusals, bad bundles and bad options end the agent with this status.
constexpr int kExitRefused = 2;

/// What the agent runs, read from the bundle before anything touches the network.
struct HostPlan {
  std::string kind;
  std::string robot_type;
  std::string planner;                   ///< The bundle's planner host.
  std::optional<format::TreeSpec> tree;  ///< None for a robot that serves no channel.
  format::BundleManifest manifest;
  std::string digest;
};

/// The endpoints of the tree's channels, owned here and lent to the tree.
struct Endpoints {
  std::vector<std::unique_ptr<dds::DdsActionClient>> clients;
  std::vector<std::unique_ptr<SupervisedClient>>
      supervised;  ///< One per client, what the tree uses.
  std::vector<std::unique_ptr<dds::DdsActionServer>> servers;
  engine::ChannelDirectory directory;
};

class Agent {
 public:
  explicit Agent(const AgentOptions& options) : o_(options), host_(options.hostName()) {}
  int run();

 private:
  template <class... Args>
  void error(fmt::format_string<Args...> format, Args&&... args) {
    fmt::print(stderr, "canopy-agent[{}]: {}\n", host_,
               fmt::format(format, std::forward<Args>(args)...));
    std::fflush(stderr);
  }
  template <class... Args>
  void note(fmt::format_string<Args...> format, Args&&... args) {
    if (!o_.quiet) error(format, std::forward<Args>(args)...);
  }

  HostPlan load();
  dds::PresenceInfo announcement(const HostPlan& plan) const;
  dds::ParticipantOptions participantOptions() const;
  /// `--secure DIR`: the host's security files, checked (security/startup_check.h). Throws
  /// with the refusal's reason.
  dds::ParticipantSecurity checkedSecurity() const;
  Endpoints makeEndpoints(dds::DdsParticipant& participant, const format::TreeSpec& spec);
  void onPresence(const dds::PresenceEvent& event);
  void onPeerJoined(const dds::PresenceInfo& peer);
  void onPeerLeft(const dds::PresenceInfo& peer);
  void requestStop(int code);
  /// A robot waits here until it has seen a planner of its bundle; false when stopped first.
  bool waitForGate();
  int tick(engine::Tree& tree);
  int idle();

  const AgentOptions& o_;
  std::string host_;
  HostPlan plan_;
  dds::ParticipantSecurity security_;
  /// This agent's announcement; set before presence starts, read by its handler.
  dds::PresenceInfo self_;
  std::unique_ptr<dds::Presence> presence_;

  std::mutex mutex_;
  std::condition_variable changed_;
  engine::TickLoop* loop_ = nullptr;  // guarded by mutex_, like the two below
  std::optional<int> stop_code_;
  bool gate_open_ = false;
  engine::Tree* tree_ = nullptr;
  /// The instance of each peer host this agent works with (the first live one of its bundle).
  std::map<std::string, std::uint64_t> members_;
  /// The tree's client endpoints, failed when their server's host leaves.
  std::vector<SupervisedClient*> supervised_;
  /// The live robots of every type, for the planner's `for each` nodes; fed from presence.
  engine::RobotDirectory robots_;
};

HostPlan Agent::load() {
  HostPlan plan;
  plan.manifest = format::loadManifest(o_.bundle_dir);
  plan.digest = bundleDigest(o_.bundle_dir);
  for (const auto& h : plan.manifest.hosts) {
    if (h.kind == "planner") plan.planner = h.name;
  }
  if (!o_.host.empty()) {
    const format::BundleHost* host = nullptr;
    std::string names;
    for (const auto& h : plan.manifest.hosts) {
      if (h.name == o_.host) host = &h;
      names += (names.empty() ? "" : ", ") + h.name;
    }
    if (!host) {
      throw OptionError(fmt::format("the bundle {} has no host `{}` (its hosts: {})", o_.bundle_dir,
                                    o_.host, names));
    }
    plan.kind = host->kind;
    plan.robot_type = host->robot_type;
    if (!host->tree.empty()) plan.tree = format::loadBundle(o_.bundle_dir, o_.host).tree;
    return plan;
  }
  const format::BundleRobotType* type = nullptr;
  for (const auto& t : plan.manifest.robot_types) {
    if (t.name == o_.robot_type) type = &t;
  }
  if (!type) {
    throw OptionError(
        fmt::format("the bundle {} has no robot type `{}`", o_.bundle_dir, o_.robot_type));
  }
  if (!type->open) {
    throw OptionError(fmt::format(
        "robot type `{}` is not open: only its named robots run (`robot *: {}` lets others join)",
        o_.robot_type, o_.robot_type));
  }
  for (const auto& h : plan.manifest.hosts) {
    if (h.name == o_.name) {
      throw OptionError(fmt::format("`{}` is a named host of the bundle: run it with --host {}",
                                    o_.name, o_.name));
    }
  }
  plan.kind = "robot";
  plan.robot_type = o_.robot_type;
  if (!type->tree.empty()) {
    plan.tree = format::loadBundleForRobot(o_.bundle_dir, o_.robot_type, o_.name).tree;
  }
  return plan;
}

dds::PresenceInfo Agent::announcement(const HostPlan& plan) const {
  dds::PresenceInfo self;
  self.host = host_;
  self.kind = plan.kind;
  self.robot_type = plan.robot_type;
  self.digest = plan.digest;
  for (const auto& s : plan.manifest.sources) self.sources.push_back({s.path, s.sha256});
  self.instance = dds::newInstanceId();
  self.start_time = std::chrono::duration_cast<std::chrono::nanoseconds>(
                        std::chrono::system_clock::now().time_since_epoch())
                        .count();
  self.pid = static_cast<std::uint32_t>(getpid());
  return self;
}

dds::ParticipantOptions Agent::participantOptions() const {
  dds::ParticipantOptions p;
  p.domain_id = o_.domain;
  p.partition = channelPartition(o_.partition, plan_.digest);
  p.transport = o_.transport == "shm" ? dds::Transport::SharedMemory : dds::Transport::UdpV4;
  p.liveliness_lease = o_.lease;
  p.discovery_server = o_.discovery_server;
  p.name = "canopy-agent/" + host_;
  p.security = security_;
  p.network = o_.network;
  return p;
}

dds::ParticipantSecurity Agent::checkedSecurity() const {
  const security::HostSecurityFiles files =
      security::findHostSecurityFiles(o_.secure, o_.bundle_dir, host_);
  security::checkHostSecurity(files, host_, o_.robot_type);
  dds::ParticipantSecurity s;
  s.identity_ca = files.ca_certificate.string();
  s.identity_certificate = files.certificate.string();
  s.private_key = files.private_key.string();
  s.identity_crl = files.crl.string();
  s.governance = files.governance.string();
  s.permissions = files.permissions.string();
  return s;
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
    for (const auto& c : plan_.manifest.channels) {
      if (!c.name.starts_with('~') || !name.ends_with(c.name.substr(1))) continue;
      const std::string robot = name.substr(1, name.size() - c.name.size());
      if (format::robotChannelName(c.name, robot) != name) continue;
      return participant_.makeClient(name, {}, contractOf(c, plan_.digest));
    }
    throw std::runtime_error(fmt::format("channel {} is not in the manifest", name));
  }

 private:
  dds::DdsParticipant& participant_;
  const HostPlan& plan_;
};

Endpoints Agent::makeEndpoints(dds::DdsParticipant& participant, const format::TreeSpec& spec) {
  Endpoints e;
  for (const auto& channel : spec.channels) {
    // A `for each` body's channels are made per robot, by the DdsChannelFactory.
    if (channel.name.starts_with('~')) continue;
    // The manifest names an open type's channels `~/...`; this robot's are `/<name>/...`.
    const format::BundleChannel* entry = nullptr;
    for (const auto& c : plan_.manifest.channels) {
      if (format::robotChannelName(c.name, host_) == channel.name) entry = &c;
    }
    if (!entry) throw OptionError(fmt::format("channel {} is not in the manifest", channel.name));
    const auto contract = contractOf(*entry, plan_.digest);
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

void Agent::onPresence(const dds::PresenceEvent& event) {
  const auto& peer = event.info;
  if (event.kind == dds::PresenceEvent::Kind::Joined) {
    onPeerJoined(peer);
  } else if (peer.host != host_ && (plan_.kind == "planner" || peer.kind == "planner")) {
    onPeerLeft(peer);
  }
}

void Agent::onPeerLeft(const dds::PresenceInfo& peer) {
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

void Agent::onPeerJoined(const dds::PresenceInfo& peer) {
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
      requestStop(kExitRefused);
    } else {
      error(
          "a second agent for host `{}` appeared (pid {}, instance {:016x}); it is refused, "
          "this one keeps running",
          host_, peer.pid, peer.instance);
    }
    return;
  }
  const bool compatible = peer.digest == plan_.digest;
  if (plan_.kind == "robot" && peer.kind == "planner") {
    if (!compatible) {
      error("refused: this robot's bundle differs from planner {}'s: {}", peer.host,
            describeMismatch(self, peer));
      requestStop(kExitRefused);
      return;
    }
    note("planner {} found", peer.host);
    std::lock_guard lock(mutex_);
    members_[peer.host] = peer.instance;
    gate_open_ = true;
    changed_.notify_all();
  } else if (plan_.kind == "planner" && peer.kind == "robot") {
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

void Agent::requestStop(int code) {
  std::lock_guard lock(mutex_);
  if (!stop_code_) stop_code_ = code;
  if (loop_) loop_->stop();
  if (tree_) tree_->wakeSignal().notify();
  changed_.notify_all();
}

bool Agent::waitForGate() {
  std::unique_lock lock(mutex_);
  if (plan_.kind != "robot") gate_open_ = true;
  changed_.wait(lock, [&] { return gate_open_ || stop_code_; });
  return !stop_code_;
}

int Agent::tick(engine::Tree& tree) {
  const bool planner = plan_.kind == "planner";
  for (;;) {
    engine::TickLoop loop(tree, o_.tick);
    {
      std::lock_guard lock(mutex_);
      if (stop_code_) return *stop_code_;
      loop_ = &loop;
    }
    const NodeStatus status = loop.run();
    {
      std::lock_guard lock(mutex_);
      loop_ = nullptr;
      if (stop_code_) return *stop_code_;
    }
    if (planner) {
      note("done: the root returned {}", format::toString(status));
      return status == NodeStatus::Success ? 0 : 1;
    }
    // A robot runs until signalled: its root finished (a server failed), so it starts again
    // at the next period rather than at once.
    const Duration period = o_.tick > Duration{0} ? o_.tick : tree.tickPeriod();
    tree.clock().sleepUntil(tree.clock().now() + period, tree.wakeSignal());
  }
}

int Agent::idle() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return stop_code_.has_value(); });
  return *stop_code_;
}

int Agent::run() {
  try {
    validate(o_);
    plan_ = load();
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
  const auto origin =
      o_.epoch ? std::chrono::steady_clock::time_point(std::chrono::nanoseconds(*o_.epoch))
               : std::chrono::steady_clock::now();
  engine::ScaledClock clock(origin, o_.speed);
  engine::HostContext context;
  context.host = host_;
  context.kind = plan_.kind;
  context.robot_type = plan_.robot_type;
  context.domain_id = o_.domain;
  context.partition = o_.partition;
  context.clock = &clock;
  context.settings = o_.settings;
  engine::setHostContext(std::move(context));
  try {
    for (const auto& plugin : o_.plugins) engine::NodeRegistry::global().loadPlugin(plugin);
  } catch (const std::exception& e) {
    error("cannot load plugin: {}", e.what());
    return kExitRefused;
  }

  ShutdownSignal signals([this](int signal) {
    note("{}: cancelling running goals and shutting down", strsignal(signal));
    requestStop(0);
  });
  try {
    auto participant = std::make_shared<dds::DdsParticipant>(participantOptions());
    // Plugins put their own topics on it (canopy/dds/process_participant.h) until the tree is
    // gone: `shared` is destroyed after `tree`.
    struct SharedParticipant {
      explicit SharedParticipant(std::shared_ptr<dds::DdsParticipant> p) {
        dds::setProcessParticipant(std::move(p));
      }
      ~SharedParticipant() { dds::setProcessParticipant(nullptr); }
      SharedParticipant(const SharedParticipant&) = delete;
      SharedParticipant& operator=(const SharedParticipant&) = delete;
    } shared(participant);
    Endpoints endpoints;
    if (plan_.tree) endpoints = makeEndpoints(*participant, *plan_.tree);
    DdsChannelFactory factory(*participant, plan_);
    std::unique_ptr<engine::Tree> tree;
    if (plan_.tree) {
      engine::TreeOptions options;
      options.clock = &clock;
      options.channels = &endpoints.directory;
      options.robots = &robots_;
      options.channel_factory = &factory;
      options.on_diagnostic = [this](const engine::RuntimeDiagnostic& d) {
        error("{}: {}", d.path, d.message);
      };
      tree = std::make_unique<engine::Tree>(*plan_.tree, std::move(options));
    }
    std::unique_ptr<engine::TransitionLog> log;
    if (tree && !o_.log.empty()) {
      log = std::make_unique<engine::TransitionLog>(o_.log, *tree);
      tree->setTransitionLog(log.get());
    }
    std::unique_ptr<engine::TreeView> view;
    if (tree && o_.view) {
      view = std::make_unique<engine::TreeView>(*tree, stdout, isatty(STDOUT_FILENO) != 0);
      tree->setObserver(view.get());
    }
    std::unique_ptr<TreePublisher> tree_publisher;  // --publish-tree (tree_publisher.h)
    if (tree && o_.publish_tree) {
      try {
        tree_publisher = std::make_unique<TreePublisher>(*participant, *tree, clock, view.get());
        tree->setObserver(tree_publisher.get());
      } catch (const std::exception& e) {
        note("no tree telemetry: {}", e.what());
      }
    }
    {
      std::lock_guard lock(mutex_);
      tree_ = tree.get();
      for (auto& client : endpoints.supervised) supervised_.push_back(client.get());
    }
    self_ = announcement(plan_);
    presence_ = std::make_unique<dds::Presence>(
        *participant, o_.partition, self_, [this](const dds::PresenceEvent& e) { onPresence(e); });
    fmt::print("canopy-agent: ready host={}\n", host_);
    std::fflush(stdout);

    int code = 0;
    if (!tree) {
      code = idle();
    } else if (waitForGate()) {
      code = tick(*tree);
    } else {
      std::lock_guard lock(mutex_);
      code = *stop_code_;
    }
    if (tree) {
      // Halting sends CANCEL for every running client goal and makes a server report its goal
      // as failed; the endpoints write at once, before the participant goes.
      tree->halt();
      if (view) view->flush();
      tree->setObserver(nullptr);
      tree->setTransitionLog(nullptr);
    }
    // A refused agent stays until the other side has heard it, so that it can log why.
    if (code == kExitRefused) presence_->lingerUntilHeard(std::chrono::seconds(2));
    presence_.reset();
    {
      std::lock_guard lock(mutex_);
      tree_ = nullptr;
      supervised_.clear();
    }
    return code;
  } catch (const std::exception& e) {
    presence_.reset();
    error("{}", e.what());
    return kExitRefused;
  }
}

}  // namespace

int runAgent(const AgentOptions& options) {
  return Agent(options).run();
}

}  // namespace canopy::agent
