#pragma once
/// SplitChecks: what makes a program impossible or costly to split. Read-only.
///
///   E0400  a robot, tree or action name that would make an invalid DDS /
///          ROS 2 topic name (`/r1/navigate/command`): only letters, digits
///          and underscores, no leading digit, no `__`, at most 252 bytes.
///   E0401  two branches of a parallel that run on different hosts write the
///          same blackboard variable: the writes come back over the network
///          in no defined order.
///   W0004  a reactive sequence/fallback re-ticks its earlier children and a
///          `while` its condition on every tick; when such a child runs on
///          another host, every tick waits for a round trip.
///   E0402  a variable of an opaque type (`Path`) used on two hosts: opaque values are C++
///          objects of one process and never travel. Used on one host only, the variable
///          lives there (the split sends it in no channel), wherever it is declared.
///
/// Before: HostAssignment ran.
/// After:  diagnostics reported; the program is unchanged.

#include "canopy/compiler/split/host_assignment.h"
#include "canopy/compiler/syntax/diagnostics.h"

namespace canopy::split {

class SplitChecks {
 public:
  SplitChecks(const SplitProgram& program, const HostAssignment& hosts, DiagnosticEngine& diags)
      : program_(program), hosts_(hosts), diags_(diags) {}
  void run();

 private:
  void checkRobotNames();
  void visit(const Node& n, HostId parent_host);
  void checkSplitName(const Node& n, HostId server);
  void checkParallel(const Node& n);
  void checkReactive(const Node& n);
  void checkOpaqueHosts();
  std::string hostName(HostId h) const;

  const SplitProgram& program_;
  const HostAssignment& hosts_;
  DiagnosticEngine& diags_;
};

}  // namespace canopy::split
