#include "canopy/monitor/live_state.h"

#include <fmt/format.h>

#include <algorithm>

#include "canopy/format/status.h"
#include "canopy/sim_launcher/trace_analysis.h"

namespace canopy::monitor {

namespace {

constexpr std::size_t kEventTail = 60;
constexpr std::size_t kEventsKept = 500;

}  // namespace

LiveState::LiveState(const FleetDescription& fleet, std::chrono::milliseconds host_timeout)
    : host_timeout_(host_timeout) {
  for (std::size_t i = 0; i < fleet.manifest.hosts.size(); ++i) {
    const format::TreeSpec& tree = fleet.trees[i];
    HostState& h = hosts_[fleet.manifest.hosts[i].name];
    h.nodes = tree.nodes.size();
    for (const format::NodeSpec& n : tree.nodes) h.ends.push_back(n.end);
    for (const format::SlotSpec& slot : tree.blackboard.slots) h.slot_names.push_back(slot.name);
    if (tree.nodes.empty()) continue;
    for (const sim_launcher::RecoveryNode& r : sim_launcher::recoveryNodes(tree)) {
      h.recovery_nodes.push_back(r.node);
      h.recovery_kinds.push_back(r.kind);
    }
  }
  for (const format::BundleChannel& c : fleet.manifest.channels) {
    ChannelState& s = channels_[c.name];
    for (const format::BundleField& f : c.command) s.command_fields.push_back(f.name);
    for (const format::BundleField& f : c.state) s.state_fields.push_back(f.name);
  }
}

double LiveState::now() const {
  return static_cast<double>(time_ns_) / 1e9;
}

void LiveState::event(double t, const std::string& robot, std::string text) {
  events_.push_back(
      {{"seq", ++event_seq_}, {"t", t}, {"robot", robot}, {"event", std::move(text)}});
  if (events_.size() > kEventsKept) events_.pop_front();
}

void LiveState::addTree(const dds::TreeStatusSample& sample, Clock::time_point now) {
  std::lock_guard lock(mutex_);
  auto it = hosts_.find(sample.host);
  // A host the bundle does not have (another fleet in the partition) is not this page's.
  if (it == hosts_.end()) return;
  HostState& h = it->second;
  if (sample.status.size() != h.nodes) return;
  time_ns_ = std::max(time_ns_, sample.time_ns);
  const double t = static_cast<double>(sample.time_ns) / 1e9;
  if (!h.alive) event(t, sample.host, h.status.empty() ? "joined" : "joined again");
  for (std::size_t k = 0; k < h.recovery_nodes.size(); ++k) {
    const std::uint32_t n = h.recovery_nodes[k];
    const char before = h.status.empty() ? 'I' : h.status[n];
    if ((before == 'I' || before == 'K') && sample.status[n] == 'R') {
      event(t, sample.host, fmt::format("{} started", h.recovery_kinds[k]));
    }
  }
  h.alive = true;
  h.heard = now;
  h.seq = sample.seq;
  h.time_ns = sample.time_ns;
  h.transitions += sample.transitions;
  changed_ |= sample.transitions > 0;
  if (h.status != sample.status) changed_ = true;
  h.status = sample.status;
  if (sample.finished.size() == h.nodes) {
    mergeFinished(h.finished, sample.finished);
    changed_ = true;
  }
  std::map<std::pair<std::uint32_t, std::string>, InstanceState> instances;
  for (const dds::TreeInstanceSample& i : sample.instances) {
    // An instance of a node that is no ForEach of this tree, or of another size, is not its.
    if (i.foreach_node >= h.nodes || h.ends[i.foreach_node] - i.foreach_node - 1 != i.status.size())
      continue;
    InstanceState& inst = instances[{i.foreach_node, i.robot}];
    inst.status = wholeTree(h.nodes, i.foreach_node + 1, i.status, 'I');
    if (auto old = h.instances.find({i.foreach_node, i.robot}); old != h.instances.end()) {
      inst.finished = std::move(old->second.finished);
    }
    if (i.finished.size() == i.status.size()) {
      mergeFinished(inst.finished,
                    wholeTree(h.nodes, i.foreach_node + 1, i.finished, dds::kNotFinished));
    }
  }
  if (instances.size() != h.instances.size()) changed_ = true;
  for (const auto& [key, inst] : instances) {
    auto old = h.instances.find(key);
    if (old == h.instances.end() || old->second.status != inst.status) changed_ = true;
  }
  h.instances = std::move(instances);
  if (sample.values.size() == h.slot_names.size() && h.values != sample.values) {
    h.values = sample.values;
    changed_ = true;
  }
}

void LiveState::mergeFinished(std::string& into, const std::string& next) {
  if (next.empty()) return;
  if (into.size() != next.size()) into.assign(next.size(), dds::kNotFinished);
  for (std::size_t k = 0; k < next.size(); ++k) {
    if (next[k] != dds::kNotFinished) into[k] = next[k];
  }
}

std::string LiveState::wholeTree(std::size_t nodes, std::uint32_t first, const std::string& body,
                                 char filler) {
  std::string out(nodes, filler);
  out.replace(first, body.size(), body);
  return out;
}

nlohmann::json LiveState::treeJson(const HostState& h) {
  nlohmann::json tree = {{"status", h.alive ? h.status : std::string(h.status.size(), 'I')},
                         {"alive", h.alive},
                         {"transitions", h.transitions}};
  // The report's representation (report_view.cpp), so the page paints both one way.
  nlohmann::json instances = nlohmann::json::array();
  if (h.alive) {
    for (const auto& [key, inst] : h.instances) {
      nlohmann::json i = {{"foreach", key.first}, {"robot", key.second}, {"status", inst.status}};
      if (!inst.finished.empty()) i["finished"] = inst.finished;
      instances.push_back(std::move(i));
    }
    if (!h.finished.empty()) tree["finished"] = h.finished;
    if (!h.values.empty()) {
      nlohmann::json values = nlohmann::json::object();
      for (std::size_t k = 0; k < h.values.size(); ++k) {
        if (!h.values[k].empty()) values[h.slot_names[k]] = h.values[k];
      }
      tree["values"] = std::move(values);
    }
  }
  tree["instances"] = std::move(instances);
  return tree;
}

void LiveState::addRobot(const sim::RobotState& state) {
  std::lock_guard lock(mutex_);
  time_ns_ = std::max(time_ns_, state.sim_time_ns);
  std::uint32_t& seen = robot_events_[state.robot];
  // Every event since the last sample heard, from the ones the sample carries: a lost sample
  // hides none (an agent started afresh counts from 0 again).
  const std::uint32_t from = state.event_seq >= seen ? seen : 0;
  const std::size_t fresh = state.event_seq - from;
  if (!state.recent_events.empty()) {
    const std::size_t n = std::min(fresh, state.recent_events.size());
    for (auto e = state.recent_events.end() - static_cast<long>(n); e != state.recent_events.end();
         ++e) {
      event(static_cast<double>(e->sim_time_ns) / 1e9, state.robot, e->text);
    }
  } else if (fresh > 0 && !state.last_event.empty()) {
    event(static_cast<double>(state.sim_time_ns) / 1e9, state.robot, state.last_event);
  }
  seen = state.event_seq;
  robots_[state.robot] = state;
  changed_ = true;
}

nlohmann::json LiveState::namedValues(const std::vector<std::string>& fields,
                                      const std::vector<format::Value>& values) {
  nlohmann::json out = nlohmann::json::object();
  for (std::size_t i = 0; i < values.size(); ++i) {
    out[i < fields.size() ? fields[i] : fmt::format("#{}", i)] = valueJson(values[i]);
  }
  return out;
}

void LiveState::addChannel(const dds::ChannelSample& sample) {
  std::lock_guard lock(mutex_);
  auto it = channels_.find(sample.channel);
  if (it == channels_.end()) return;
  ChannelState& c = it->second;
  const std::string kind = dds::channelSampleKind(sample);
  // The lower 32 bits name the goal; the upper ones are the client's session.
  const std::uint64_t goal = sample.goal_id & 0xFFFFFFFFu;
  switch (sample.topic) {
    case dds::ChannelSample::Topic::Command:
      c.command = {
          {"kind", kind}, {"goal", goal}, {"values", namedValues(c.command_fields, sample.values)}};
      c.goal_id = sample.goal_id;
      break;
    case dds::ChannelSample::Topic::State:
      c.state = namedValues(c.state_fields, sample.values);
      break;
    case dds::ChannelSample::Topic::Status:
      c.status = fmt::format("{} (goal {})", kind, goal);
      if (!sample.values.empty()) c.state = namedValues(c.state_fields, sample.values);
      if (kind == "FAILED" || kind == "REJECTED") {
        event(now(), sim_launcher::channelRobot(sample.channel),
              fmt::format("{}: goal {} {}", sample.channel, goal, kind));
      }
      break;
  }
  changed_ = true;
}

void LiveState::expire(Clock::time_point now) {
  std::lock_guard lock(mutex_);
  for (auto& [name, h] : hosts_) {
    if (h.alive && now - h.heard > host_timeout_) {
      h.alive = false;
      event(this->now(), name, "left (its tree telemetry went silent)");
      changed_ = true;
    }
  }
}

bool LiveState::changed() const {
  std::lock_guard lock(mutex_);
  return changed_;
}

std::uint64_t LiveState::eventCount() const {
  std::lock_guard lock(mutex_);
  return event_seq_;
}

nlohmann::json LiveState::state() {
  std::lock_guard lock(mutex_);
  changed_ = false;
  nlohmann::json trees = nlohmann::json::object();
  for (auto& [name, h] : hosts_) {
    if (h.status.empty()) continue;
    trees[name] = treeJson(h);
    // A flash is shown once: the next state says what finished since this one.
    h.finished.clear();
    for (auto& [key, inst] : h.instances) inst.finished.clear();
  }
  nlohmann::json robots = nlohmann::json::object();
  for (const auto& [name, r] : robots_) {
    robots[name] = {{"x", r.x},
                    {"y", r.y},
                    {"yaw", r.yaw},
                    {"battery", r.battery},
                    {"charging", r.charging},
                    {"nav", sim::toString(r.nav_state)},
                    {"goals_reached", r.goals_reached},
                    {"goal", r.has_goal ? nlohmann::json::array({r.goal_x, r.goal_y})
                                        : nlohmann::json(nullptr)}};
  }
  nlohmann::json channels = nlohmann::json::object();
  for (const auto& [name, c] : channels_) {
    channels[name] = {
        {"command", c.command},
        {"state", c.state},
        {"status", c.status.empty() ? nlohmann::json(nullptr) : nlohmann::json(c.status)}};
  }
  nlohmann::json events = nlohmann::json::array();
  for (std::size_t i = events_.size() > kEventTail ? events_.size() - kEventTail : 0;
       i < events_.size(); ++i) {
    events.push_back(events_[i]);
  }
  return {{"type", "state"},  {"version", 1},         {"t", now()},      {"trees", trees},
          {"robots", robots}, {"channels", channels}, {"events", events}};
}

}  // namespace canopy::monitor
