#include "canopy/sim_launcher/trace_analysis.h"

#include <fmt/format.h>

#include <algorithm>
#include <span>
#include <stdexcept>

#include "canopy/format/status.h"

namespace canopy::sim_launcher {
namespace {

using engine::TraceRecord;
using engine::TraceSet;
using format::NodeKind;
using format::NodeStatus;
using format::TreeSpec;

double seconds(format::Duration d) {
  return static_cast<double>(d.count()) * 1e-9;
}

bool isLeaf(const format::NodeSpec& n) {
  return n.kind == NodeKind::UserNode || n.kind == NodeKind::Sleep ||
         n.kind == NodeKind::Condition || n.kind == NodeKind::ActionClient;
}

bool finished(NodeStatus s) {
  return s == NodeStatus::Success || s == NodeStatus::Failure;
}

std::string valueText(const format::Value& v) {
  if (const auto* s = v.get<std::string>()) return *s;
  if (const auto* d = v.get<double>()) return fmt::format("{:g}", *d);
  if (const auto* i = v.get<std::int64_t>()) return fmt::format("{}", *i);
  if (const auto* b = v.get<bool>()) return *b ? "true" : "false";
  if (const auto* t = v.get<format::Duration>()) return fmt::format("{:g}s", seconds(*t));
  return "?";
}

/// The children of node `i`.
std::vector<std::uint32_t> children(const TreeSpec& tree, std::uint32_t i) {
  std::vector<std::uint32_t> out;
  for (std::uint32_t c = i + 1; c < tree.nodes[i].end; c = tree.nodes[c].end) out.push_back(c);
  return out;
}

bool inside(const TreeSpec& tree, std::uint32_t root, std::uint32_t node) {
  return node >= root && node < tree.nodes[root].end;
}

TraceSet loadChecked(const std::string& log, const TreeSpec& tree) {
  TraceSet set = TraceSet::load({log});
  if (set.hosts().empty() || set.hosts()[0].paths.size() != tree.nodes.size()) {
    throw std::runtime_error(log + ": the log does not describe this bundle's tree");
  }
  return set;
}

/// The runs of `recovery` (a subtree): from each start until it finishes. A tick's records come
/// deepest first (a leaf before the node that returns its status), so each tick's records are
/// taken together: the trigger, then the start, the actions and the end.
void collectRuns(const TreeSpec& tree, const std::vector<TraceRecord>& records,
                 std::uint32_t recovery, std::uint32_t trigger_root, RecoveryRun proto,
                 std::uint32_t retry_node, std::vector<RecoveryRun>& out) {
  RecoveryRun* open = nullptr;
  std::string last_trigger;
  std::size_t first = out.size();
  for (std::size_t begin = 0, end = 0; begin < records.size(); begin = end) {
    while (end < records.size() && records[end].time == records[begin].time) ++end;
    const std::span<const TraceRecord> tick(records.data() + begin, end - begin);
    for (const TraceRecord& r : tick) {
      const format::NodeSpec& n = tree.nodes[r.node];
      if (isLeaf(n) && inside(tree, trigger_root, r.node) && finished(r.to)) {
        last_trigger = leafText(n) + " " + std::string(toString(r.to));
      }
    }
    for (const TraceRecord& r : tick) {
      if (open == nullptr && isRecoveryStart({recovery, trigger_root, {}, retry_node}, r)) {
        out.push_back(proto);
        open = &out.back();
        open->start = seconds(r.time);
        open->trigger = last_trigger;
      }
    }
    if (open == nullptr) continue;
    for (const TraceRecord& r : tick) {
      const format::NodeSpec& n = tree.nodes[r.node];
      if (isLeaf(n) && inside(tree, recovery, r.node) && r.from == NodeStatus::Idle &&
          r.to != NodeStatus::Idle) {
        open->actions.push_back(leafText(n));
        open->action_times.push_back(seconds(r.time));
      }
    }
    for (const TraceRecord& r : tick) {
      if (open != nullptr && r.node == recovery && (finished(r.to) || r.to == NodeStatus::Idle) &&
          r.from != NodeStatus::Idle) {
        open->end = seconds(r.time);
        open->result = r.to == NodeStatus::Idle ? "HALTED" : std::string(toString(r.to));
        open = nullptr;
        last_trigger.clear();
      } else if (open != nullptr && r.node == recovery && r.from == NodeStatus::Idle &&
                 finished(r.to)) {
        open->end = seconds(r.time);
        open->result = std::string(toString(r.to));
        open = nullptr;
        last_trigger.clear();
      }
    }
  }
  if (open != nullptr) open->result = "RUNNING";
  if (retry_node == UINT32_MAX) return;
  // Task recoveries: a recovery that succeeded ticks the first child again in the same tick;
  // how did that retry end?
  for (std::size_t i = first; i < out.size(); ++i) {
    if (out[i].end < 0 || out[i].result != "SUCCESS") continue;
    for (const TraceRecord& r : records) {
      const double t = seconds(r.time);
      if (t < out[i].end || r.node != retry_node) continue;
      if (!out[i].retried) {
        if (t > out[i].end) break;
        // The first child's own failure and reset share the tick; its new start follows them.
        if (r.from != NodeStatus::Idle || r.to == NodeStatus::Idle) continue;
      }
      out[i].retried = true;
      if (finished(r.to)) {
        out[i].retry_result = std::string(toString(r.to));
        break;
      }
    }
  }
}

}  // namespace

std::vector<ActionSummary> summarizeActions(const RecoveryRun& run) {
  std::vector<ActionSummary> out;
  const bool timed = run.action_times.size() == run.actions.size();
  for (std::size_t i = 0; i < run.actions.size(); ++i) {
    const double t = timed ? run.action_times[i] : 0;
    auto known = std::find_if(out.begin(), out.end(),
                              [&](const ActionSummary& a) { return a.action == run.actions[i]; });
    if (known == out.end()) {
      out.push_back({run.actions[i], 1, t, t});
    } else {
      ++known->count;
      known->last = t;
    }
  }
  return out;
}

std::string actionSummaryText(const RecoveryRun& run) {
  const bool timed = run.action_times.size() == run.actions.size();
  std::string out;
  for (const ActionSummary& a : summarizeActions(run)) {
    if (!out.empty()) out += ", ";
    out += a.action;
    if (a.count == 1) continue;
    out += fmt::format(" \u00d7{}", a.count);
    if (timed) out += fmt::format(" ({:.1f} s)", a.last - a.first);
  }
  return out;
}

std::string leafText(const format::NodeSpec& node) {
  if (node.kind == NodeKind::Sleep) return fmt::format("Wait({:g}s)", seconds(node.duration));
  if (node.kind != NodeKind::UserNode) return node.name;
  std::string args;
  for (const format::PortBinding& p : node.ports()) {
    if (p.slot >= 0) continue;
    args += fmt::format("{}{}={}", args.empty() ? "" : ", ", p.port, valueText(p.constant));
  }
  return args.empty() ? node.userType() : node.userType() + "(" + args + ")";
}

std::vector<RecoveryNode> recoveryNodes(const TreeSpec& tree) {
  std::vector<RecoveryNode> out;
  if (tree.nodes.empty()) return out;
  // The robot's recovery tree: root Fallback(task_server, recovery).
  const std::vector<std::uint32_t> top = children(tree, 0);
  if (tree.nodes[0].kind == NodeKind::Fallback && top.size() == 2) {
    out.push_back({top[1], top[0], "recovery tree", UINT32_MAX});
  }
  // Every `recovery` node: its second child recovers from its first child's failure. The run
  // is named by the `recovery` node itself.
  for (std::uint32_t i = 0; i < tree.nodes.size(); ++i) {
    if (tree.nodes[i].kind != NodeKind::Recovery) continue;
    const std::vector<std::uint32_t> kids = children(tree, i);
    if (kids.size() == 2) out.push_back({kids[1], kids[0], "task recovery", kids[0]});
  }
  return out;
}

bool isRecoveryStart(const RecoveryNode& recovery, const TraceRecord& record) {
  return record.node == recovery.node && record.from == NodeStatus::Idle &&
         record.to != NodeStatus::Idle;
}

bool isClientFailure(const TreeSpec& tree, const TraceRecord& record) {
  return record.node < tree.nodes.size() &&
         tree.nodes[record.node].kind == NodeKind::ActionClient && record.to == NodeStatus::Failure;
}

std::string channelRobot(const std::string& channel) {
  const std::size_t slash = channel.find('/', 1);
  return channel.substr(1, slash == std::string::npos ? std::string::npos : slash - 1);
}

std::vector<RecoveryRun> analyzeRobotRecoveries(const std::string& robot, const TreeSpec& tree,
                                                const std::vector<std::string>& logs) {
  std::vector<RecoveryRun> out;
  const std::vector<RecoveryNode> recoveries = recoveryNodes(tree);
  for (const std::string& log : logs) {
    const TraceSet set = loadChecked(log, tree);
    for (const RecoveryNode& rn : recoveries) {
      RecoveryRun proto;
      proto.robot = robot;
      proto.kind = rn.kind;
      // A task recovery is named by its `recovery` node, the parent of its first child.
      const std::uint32_t named =
          rn.retry_node == UINT32_MAX ? rn.node : static_cast<std::uint32_t>(rn.retry_node - 1);
      proto.node = set.hosts()[0].paths[named];
      collectRuns(tree, set.records(), rn.node, rn.trigger_root, proto, rn.retry_node, out);
    }
  }
  return out;
}

std::vector<ClientFailure> analyzeClientFailures(const TreeSpec& tree, const std::string& log) {
  const TraceSet set = loadChecked(log, tree);
  std::vector<double> started(tree.nodes.size(), 0.0);
  std::vector<ClientFailure> out;
  for (const TraceRecord& r : set.records()) {
    const format::NodeSpec& n = tree.nodes[r.node];
    if (n.kind != NodeKind::ActionClient) continue;
    if (r.from == NodeStatus::Idle) started[r.node] = seconds(r.time);
    if (!isClientFailure(tree, r)) continue;
    ClientFailure f;
    f.channel = n.channel >= 0 ? tree.channels[static_cast<std::size_t>(n.channel)].name : "";
    f.robot = channelRobot(f.channel);
    f.node = set.hosts()[0].paths[r.node];
    f.start = started[r.node];
    f.t = seconds(r.time);
    out.push_back(std::move(f));
  }
  return out;
}

}  // namespace canopy::sim_launcher
