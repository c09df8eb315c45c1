#include "canopy/sim_launcher/progress_view.h"

#include <fmt/format.h>

namespace canopy::sim_launcher {
namespace {

std::string goalText(const RobotRecord& r) {
  if (!r.last.has_goal) return "no goal";
  if (r.current_goal >= 0) {
    return fmt::format("goal {} ({:.1f}, {:.1f})", r.current_goal, r.last.goal_x, r.last.goal_y);
  }
  return fmt::format("goal ({:.1f}, {:.1f})", r.last.goal_x, r.last.goal_y);
}

std::string stateText(const RobotRecord& r) {
  if (!r.powered) return "powered off";
  if (!r.seen) return "starting";
  return r.last.charging ? r.last.nav_state + ", charging" : r.last.nav_state;
}

/// What must change for the plain view to print a robot again.
std::string key(const RobotRecord& r) {
  return fmt::format("{}|{}|{}|{}", goalText(r), stateText(r), r.laps, r.lap_progress.size());
}

}  // namespace

ProgressView::ProgressView(std::ostream& out, bool terminal, int target_laps)
    : out_(out), terminal_(terminal), target_laps_(target_laps) {}

std::string ProgressView::line(const RobotRecord& r, int target_laps) {
  const std::string laps =
      target_laps > 0 ? fmt::format("{}/{}", r.laps, target_laps) : fmt::format("{}", r.laps);
  return fmt::format("{:<6} {:<22} {:<20} battery {:>3.0f}%  laps {}  reached {}  {:.1f} m", r.name,
                     goalText(r), stateText(r), r.last.battery * 100.0, laps, r.visits.size(),
                     r.distance);
}

void ProgressView::update(const std::vector<RobotRecord>& robots, double sim_seconds) {
  if (terminal_) {
    if (drawn_lines_ > 0) out_ << "\x1b[" << drawn_lines_ << "F";
    out_ << "\x1b[2K" << fmt::format("t = {:7.1f} s (simulated)", sim_seconds) << '\n';
    for (const RobotRecord& r : robots) {
      const char* colour = !r.powered                                   ? "\x1b[31m"
                           : r.laps >= target_laps_ && target_laps_ > 0 ? "\x1b[32m"
                                                                        : "";
      out_ << "\x1b[2K" << colour << line(r, target_laps_) << (*colour ? "\x1b[0m" : "") << '\n';
    }
    drawn_lines_ = static_cast<int>(robots.size()) + 1;
    out_.flush();
    return;
  }
  last_keys_.resize(robots.size());
  for (std::size_t i = 0; i < robots.size(); ++i) {
    std::string k = key(robots[i]);
    if (k == last_keys_[i]) continue;
    last_keys_[i] = std::move(k);
    out_ << fmt::format("[{:7.1f} s] ", sim_seconds) << line(robots[i], target_laps_) << '\n';
  }
  out_.flush();
}

void ProgressView::finish(const std::vector<RobotRecord>& robots, double sim_seconds) {
  update(robots, sim_seconds);
  drawn_lines_ = 0;
}

}  // namespace canopy::sim_launcher
