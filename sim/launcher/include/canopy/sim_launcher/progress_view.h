#pragma once

/// The live terminal view of `canopy sim`: one line per robot (current goal, navigation state,
/// battery, laps done). On a terminal the lines are redrawn in place with ANSI escapes; otherwise
/// (a pipe, a log file, a test) a robot's line is printed again only when its goal, state, laps
/// or power changed, so the output stays readable as a log.

#include <ostream>
#include <string>
#include <vector>

#include "canopy/sim_launcher/fleet_monitor.h"

namespace canopy::sim_launcher {

class ProgressView {
 public:
  ProgressView(std::ostream& out, bool terminal, int target_laps);

  /// Draws the robots' state at simulated time `sim_seconds`.
  void update(const std::vector<RobotRecord>& robots, double sim_seconds);
  /// Leaves the view: on a terminal the cursor ends below the last line.
  void finish(const std::vector<RobotRecord>& robots, double sim_seconds);

  /// The text of one robot's line, without colour: "r1  goal 2 (9.0, 5.0)  following ...".
  static std::string line(const RobotRecord& robot, int target_laps);

 private:
  std::ostream& out_;
  bool terminal_;
  int target_laps_;
  int drawn_lines_ = 0;
  std::vector<std::string> last_keys_;
};

}  // namespace canopy::sim_launcher
