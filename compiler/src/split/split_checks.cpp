#include "canopy/compiler/split/split_checks.h"

#include <map>
#include <set>

#include "canopy/compiler/split/blackboard_access.h"
#include "canopy/format/channel_names.h"

namespace canopy::split {

void SplitChecks::run() {
  checkRobotNames();
  if (program_.instantiated) visit(*program_.instantiated, kPlannerHost);
  for (const NodePtr& r : program_.recoveries) {
    if (r) visit(*r, hosts_.host(*r));
  }
  checkOpaqueHosts();
}

void SplitChecks::checkOpaqueHosts() {
  struct FirstUse {
    HostId host;
    const Access* access;
  };
  std::vector<Access> accesses;
  if (program_.instantiated) accesses = blackboardAccesses(*program_.instantiated);
  for (const NodePtr& r : program_.recoveries) {
    if (!r) continue;
    std::vector<Access> more = blackboardAccesses(*r);
    accesses.insert(accesses.end(), more.begin(), more.end());
  }
  std::map<VarRef, FirstUse> first;
  std::set<VarRef> reported;
  for (const Access& a : accesses) {
    if (a.var.symbol->type.kind != TypeKind::Opaque || !a.node) continue;
    const HostId h = hosts_.host(*a.node);
    auto [it, inserted] = first.try_emplace(a.var, FirstUse{h, &a});
    if (inserted || it->second.host == h || !reported.insert(a.var).second) continue;
    const std::string& name = a.var.symbol->name;
    auto& d = diags_.report(DiagCode::E0402, a.at->range,
                            "`{}` holds a `{}`, an opaque value, and is used on {} and on {}: "
                            "opaque values never leave the host that made them",
                            name, a.var.symbol->type.str(), hostName(it->second.host), hostName(h));
    d.notes.push_back({it->second.access->at->range,
                       fmt::format("first used here, on {}", hostName(it->second.host))});
    d.notes.push_back({{},
                       "keep every use on one host, e.g. declare the variable in a tree that "
                       "runs on the robot (`tree GoTo(goal: Pose2D) on Turtle { var path: Path; "
                       "... }`) and call that tree"});
  }
}

std::string SplitChecks::hostName(HostId h) const {
  const Host& host = program_.hosts.at(h);
  switch (host.kind) {
    case HostKind::Planner:
      return "the planner `" + host.name + "`";
    case HostKind::Robot:
      return "the robot `" + host.name + "`";
    case HostKind::EachRobot:
      return "each `" + host.robot_type + "` robot";
  }
  return host.name;
}

void SplitChecks::checkRobotNames() {
  for (const Host& h : program_.hosts) {
    if (h.kind != HostKind::Robot) continue;
    std::string why = format::invalidTopicTokenReason(h.name);
    if (why.empty()) continue;
    diags_
        .report(DiagCode::E0400, h.symbol->range,
                "the robot name `{}` cannot be a DDS topic namespace: {}", h.name, why)
        .notes.push_back({{}, fmt::format("its topics would be `/{}/...`", h.name)});
  }
}

void SplitChecks::visit(const Node& n, HostId parent_host) {
  HostId host = hosts_.host(n);
  if (host != parent_host) checkSplitName(n, host);
  if (n.kind == IrNodeKind::Composite) {
    if (n.composite == ast::CompositeKind::Parallel ||
        n.composite == ast::CompositeKind::ParallelAll) {
      checkParallel(n);
    }
  }
  checkReactive(n);
  for (const NodePtr& c : n.children) visit(*c, host);
}

void SplitChecks::checkSplitName(const Node& n, HostId server) {
  std::string label = splitLabel(n);
  std::string token = topicToken(label);
  std::string why = format::invalidTopicTokenReason(token);
  std::string topic = format::channelTopics(topicPrefix(program_.hosts.at(server), token)).command;
  if (why.empty() && topic.size() > format::kMaxTopicLength) {
    why = fmt::format("`{}` is {} bytes long, more than DDS allows ({})", topic, topic.size(),
                      format::kMaxTopicLength);
  }
  if (why.empty()) return;
  auto& d = diags_.report(DiagCode::E0400, n.range,
                          "this call runs on {} and needs the topic `{}`, which is invalid: {}",
                          hostName(server), topic, why);
  if (n.target) d.notes.push_back({n.target->range, fmt::format("`{}` declared here", label)});
}

void SplitChecks::checkParallel(const Node& n) {
  struct FirstWrite {
    std::size_t child;
    const Access* access;
  };
  std::vector<std::vector<Access>> per_child;
  for (const NodePtr& c : n.children) per_child.push_back(blackboardAccesses(*c));
  std::map<VarRef, FirstWrite> first;
  for (std::size_t i = 0; i < per_child.size(); ++i) {
    HostId hi = hosts_.host(*n.children[i]);
    for (const Access& a : per_child[i]) {
      if (!a.write) continue;
      auto [it, inserted] = first.try_emplace(a.var, FirstWrite{i, &a});
      if (inserted || it->second.child == i) continue;
      HostId hj = hosts_.host(*n.children[it->second.child]);
      if (hi == hj) continue;
      const std::string& name = a.var.symbol->name;
      auto& d = diags_.report(DiagCode::E0401, a.at->range,
                              "`{}` is written by two branches of this parallel that run on "
                              "different hosts, {} and {}",
                              name, hostName(hj), hostName(hi));
      d.notes.push_back(
          {it->second.access->at->range, fmt::format("also written here, on {}", hostName(hj))});
      d.notes.push_back({{},
                         "the results come back over DDS in no defined order; give each branch "
                         "its own variable"});
      it->second = FirstWrite{i, &a};
    }
  }
}

void SplitChecks::checkReactive(const Node& n) {
  std::size_t reevaluated = 0;
  const char* what = nullptr;
  if (n.kind == IrNodeKind::Composite && n.composite == ast::CompositeKind::ReactiveSequence) {
    reevaluated = n.children.empty() ? 0 : n.children.size() - 1;
    what = "reactive sequence";
  } else if (n.kind == IrNodeKind::Composite &&
             n.composite == ast::CompositeKind::ReactiveFallback) {
    reevaluated = n.children.empty() ? 0 : n.children.size() - 1;
    what = "reactive fallback";
  } else if (n.kind == IrNodeKind::WhileDoElse) {
    reevaluated = 1;
    what = "while loop";
  } else {
    return;
  }
  HostId host = hosts_.host(n);
  for (std::size_t i = 0; i < reevaluated && i < n.children.size(); ++i) {
    const Node& c = *n.children[i];
    HostId ch = hosts_.host(c);
    if (ch == host) continue;
    diags_
        .report(DiagCode::W0004, c.range,
                "this {} runs on {} and re-evaluates this node, which runs on {}, on every "
                "tick: each tick waits for a round trip over DDS",
                what, hostName(host), hostName(ch))
        .notes.push_back(
            {n.range, "move the whole node to one host, or use a non-reactive node here"});
  }
}

}  // namespace canopy::split
