#pragma once
/// SplitPass: cuts the instantiated tree into one tree per host.
///
/// Rewrites: every maximal subtree S whose host differs from its parent's
/// host (the root's parent is the planner) into
///   - an ActionClient for a new channel a_i in the parent's tree, and
///   - ActionServer(a_i, S) among the servers of S's host.
/// The channel's command c_i lists the values S reads from the caller's
/// blackboard (a call's input ports, by port name; any other outside
/// variable, by name); its state x_i the values S writes back (output ports,
/// outside variables), which the client writes to the caller's blackboard.
/// Topics are `/<robot>/<token>/{command,state,status}`, token the snake_case
/// name of what was cut out (`navigate`), `_2`, `_3` for later cuts of the
/// same name on the same robot, numbered in source order.
///
/// Then each robot's root: its one server, or ServerSet(servers...) when it
/// serves several channels (each server runs the goal that arrived on its
/// channel); under Fallback(root, recovery) when its robot type has a
/// `recovery` tree (eq. 3). A robot that serves nothing gets no tree.
///
/// Before: HostAssignment ran; SplitChecks found no errors.
/// After:  `instantiated` and `recoveries` are empty; `trees` has one entry
///         per host; no node's subtree spans two hosts; `channels` is filled.

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "canopy/compiler/split/host_assignment.h"

namespace canopy::split {

class SplitPass {
 public:
  SplitPass(SplitProgram& program, const HostAssignment& hosts)
      : program_(program), hosts_(hosts) {}
  void run();

 private:
  void process(NodePtr& slot, HostId parent_host);
  Channel makeChannel(const Node& cut, HostId client, HostId server);
  NodePtr newNode(IrNodeKind kind, const Node& like);
  NodePtr robotRoot(HostId h);

  SplitProgram& program_;
  const HostAssignment& hosts_;
  std::vector<std::vector<NodePtr>> servers_;  ///< per host, in channel order
  std::map<std::pair<HostId, std::string>, int> token_uses_;
};

}  // namespace canopy::split
