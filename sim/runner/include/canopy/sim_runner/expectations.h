#pragma once

/// Decides a test's expectations while its fleet runs (a RunListener of FleetRun): each one
/// passes, or breaks at a simulated time with what was seen instead. The run stops at the first
/// broken expectation, or as soon as every expectation has passed.

#include <string>
#include <vector>

#include "canopy/sim_launcher/trace_analysis.h"
#include "canopy/sim_runner/fleet_run.h"
#include "canopy/sim_runner/test_file.h"

namespace canopy::sim_runner {

struct Outcome {
  enum class State { Open, Passed, Broken };
  State state = State::Open;
  double t = 0;      ///< When it was decided (simulated seconds).
  std::string seen;  ///< Broken: what happened instead.
};

class ExpectationChecker final : public RunListener {
 public:
  ExpectationChecker(const TestFile& file, const FleetRun& run);

  void onTransition(double t, const std::string& host, std::uint32_t node, NodeStatus from,
                    NodeStatus to) override;
  void onGoalReached(double t, const std::string& robot, int goal, double x, double y) override;
  bool onInstant(double t) override;
  void onEnd(double t) override;

  /// One per expectation of the file, in its order.
  const std::vector<Outcome>& outcomes() const { return outcomes_; }
  /// The first expectation that broke (by time, then by position in the file), or -1.
  int firstBroken() const;

 private:
  void pass(std::size_t i, double t);
  void breakAt(std::size_t i, double t, std::string seen);
  std::string lapsSeen(const Expectation& e) const;
  std::string visitsSeen(const std::string& robot) const;

  const TestFile& file_;
  const FleetRun& run_;
  std::vector<Outcome> outcomes_;
  std::size_t open_ = 0;
  bool broken_ = false;
  bool watch_bodies_ = false;
  std::string planner_;
  /// Per robot: the goals it reached, in order.
  std::vector<std::pair<std::string, std::vector<std::pair<double, int>>>> visits_;
  /// Per expectation index (Recovery): the robot's recovery nodes that match it.
  std::vector<std::vector<sim_launcher::RecoveryNode>> recoveries_;
  /// Per expectation index (Order): how many of its goals were reached in order.
  std::vector<std::size_t> progress_;
  double closest_ = 1e300;
  std::string closest_pair_;
  double closest_t_ = 0;
};

}  // namespace canopy::sim_runner
