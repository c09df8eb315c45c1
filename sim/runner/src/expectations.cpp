#include "canopy/sim_runner/expectations.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

#include "canopy/engine/transition_log.h"

namespace canopy::sim_runner {
namespace {

using Kind = Expectation::Kind;
using State = Outcome::State;

/// How near a goal's pose a robot must stop to have reached it (as the run report counts it).
constexpr double kPoseTolerance = 0.3;

std::string at(double t) {
  return fmt::format("{:.1f} s", t);
}

}  // namespace

ExpectationChecker::ExpectationChecker(const TestFile& file, const FleetRun& run)
    : file_(file),
      run_(run),
      outcomes_(file.expectations.size()),
      open_(file.expectations.size()),
      recoveries_(file.expectations.size()),
      progress_(file.expectations.size(), 0) {
  const std::vector<std::string> hosts = run.hosts();
  planner_ = hosts.back();
  for (const std::string& r : run.robots()) visits_.push_back({r, {}});
  for (std::size_t i = 0; i < file.expectations.size(); ++i) {
    const Expectation& e = file.expectations[i];
    if (e.kind == Kind::Clearance) watch_bodies_ = true;
    if (e.kind != Kind::Recovery) continue;
    const format::TreeSpec* tree = run.tree(e.robot);
    const std::vector<std::string> paths = run.nodePaths(e.robot);
    for (const sim_launcher::RecoveryNode& rn : sim_launcher::recoveryNodes(*tree)) {
      if (e.node.empty() || paths[rn.node].find(e.node) != std::string::npos) {
        recoveries_[i].push_back(rn);
      }
    }
  }
}

void ExpectationChecker::pass(std::size_t i, double t) {
  if (outcomes_[i].state != State::Open) return;
  outcomes_[i] = {State::Passed, t, {}};
  --open_;
}

void ExpectationChecker::breakAt(std::size_t i, double t, std::string seen) {
  if (outcomes_[i].state != State::Open) return;
  outcomes_[i] = {State::Broken, t, std::move(seen)};
  --open_;
  broken_ = true;
}

int ExpectationChecker::firstBroken() const {
  int best = -1;
  for (std::size_t i = 0; i < outcomes_.size(); ++i) {
    if (outcomes_[i].state != State::Broken) continue;
    if (best < 0 || outcomes_[i].t < outcomes_[static_cast<std::size_t>(best)].t) {
      best = static_cast<int>(i);
    }
  }
  return best;
}

std::string ExpectationChecker::lapsSeen(const Expectation& e) const {
  std::vector<std::string> parts;
  for (const std::string& r : e.robots.empty() ? run_.robots() : e.robots) {
    const int laps = run_.lapsOf(r);
    if (laps < e.count)
      parts.push_back(fmt::format("{} completed {} lap{}", r, laps, laps == 1 ? "" : "s"));
  }
  return fmt::format("{}", fmt::join(parts, ", "));
}

std::string ExpectationChecker::visitsSeen(const std::string& robot) const {
  for (const auto& [name, visits] : visits_) {
    if (name != robot) continue;
    if (visits.empty()) return robot + " reached no goal";
    std::vector<std::string> parts;
    for (const auto& [t, goal] : visits) parts.push_back(fmt::format("{} at {}", goal, at(t)));
    return fmt::format("{} reached goals {}", robot, fmt::join(parts, ", "));
  }
  return {};
}

void ExpectationChecker::onTransition(double t, const std::string& host, std::uint32_t node,
                                      NodeStatus from, NodeStatus to) {
  engine::TraceRecord record{};
  record.time = format::Duration(std::llround(t * 1e9));
  record.node = node;
  record.from = from;
  record.to = to;
  for (std::size_t i = 0; i < file_.expectations.size(); ++i) {
    const Expectation& e = file_.expectations[i];
    if (outcomes_[i].state != State::Open) continue;
    switch (e.kind) {
      case Kind::Recovery: {
        if (host != e.robot) break;
        for (const sim_launcher::RecoveryNode& rn : recoveries_[i]) {
          if (!sim_launcher::isRecoveryStart(rn, record)) continue;
          if (e.never) {
            breakAt(i, t, fmt::format("{} of {} ran at {}", rn.kind, e.robot, at(t)));
          } else {
            pass(i, t);
          }
          break;
        }
        break;
      }
      case Kind::ClientFails: {
        if (host != planner_) break;
        const format::TreeSpec& tree = *run_.tree(planner_);
        if (!sim_launcher::isClientFailure(tree, record)) break;
        const std::int32_t channel = tree.nodes[node].channel;
        if (channel < 0 || tree.channels[static_cast<std::size_t>(channel)].name != e.channel)
          break;
        if (t >= e.after && t <= e.after + e.within) pass(i, t);
        break;
      }
      case Kind::NodeStatus:
        if (e.never && host == e.host && node == e.node_index && to == e.status) {
          breakAt(i, t,
                  fmt::format("it turned {} at {} (from {})", toString(to), at(t), toString(from)));
        }
        break;
      default:
        break;
    }
  }
}

void ExpectationChecker::onGoalReached(double t, const std::string& robot, int goal, double x,
                                       double y) {
  for (auto& [name, visits] : visits_) {
    if (name == robot) visits.emplace_back(t, goal);
  }
  for (std::size_t i = 0; i < file_.expectations.size(); ++i) {
    const Expectation& e = file_.expectations[i];
    if (outcomes_[i].state != State::Open) continue;
    switch (e.kind) {
      case Kind::Reaches:
        if (robot != e.robot || t < e.after) break;
        if (e.pose ? std::hypot(x - e.pose->first, y - e.pose->second) <= kPoseTolerance
                   : goal == e.goal) {
          pass(i, t);
        }
        break;
      case Kind::Order:
        if (robot != e.robot) break;
        if (goal != e.goals[progress_[i]]) {
          breakAt(i, t,
                  fmt::format("{} reached goal {} at {} where goal {} was next ({})", robot, goal,
                              at(t), e.goals[progress_[i]], visitsSeen(robot)));
        } else if (++progress_[i] == e.goals.size()) {
          pass(i, t);
        }
        break;
      case Kind::Laps: {
        const std::vector<std::string> robots = e.robots.empty() ? run_.robots() : e.robots;
        if (std::all_of(robots.begin(), robots.end(),
                        [&](const std::string& r) { return run_.lapsOf(r) >= e.count; })) {
          pass(i, t);
        }
        break;
      }
      default:
        break;
    }
  }
}

bool ExpectationChecker::onInstant(double t) {
  if (watch_bodies_) {
    const std::vector<sim::RobotState> bodies = run_.bodies();
    for (std::size_t a = 0; a < bodies.size(); ++a) {
      for (std::size_t b = a + 1; b < bodies.size(); ++b) {
        const double d = std::hypot(bodies[a].x - bodies[b].x, bodies[a].y - bodies[b].y);
        for (std::size_t i = 0; i < file_.expectations.size(); ++i) {
          const Expectation& e = file_.expectations[i];
          if (e.kind != Kind::Clearance || outcomes_[i].state != State::Open) continue;
          const double allowed = e.distance >= 0 ? e.distance : bodies[a].radius + bodies[b].radius;
          if (d < allowed) {
            breakAt(i, t,
                    fmt::format("{} and {} were {:.2f} m apart at {} ({} {:.2f} m)",
                                bodies[a].robot, bodies[b].robot, d, at(t),
                                e.distance >= 0 ? "less than" : "their radii sum", allowed));
          }
        }
        if (d < closest_) {
          closest_ = d;
          closest_t_ = t;
          closest_pair_ = bodies[a].robot + "-" + bodies[b].robot;
        }
      }
    }
  }
  for (std::size_t i = 0; i < file_.expectations.size(); ++i) {
    const Expectation& e = file_.expectations[i];
    if (outcomes_[i].state != State::Open) continue;
    switch (e.kind) {
      case Kind::Laps:
        if (e.within >= 0 && t > e.within)
          breakAt(i, e.within, lapsSeen(e) + " by " + at(e.within));
        break;
      case Kind::Reaches:
        if (e.within >= 0 && t > e.within) {
          breakAt(i, e.within, visitsSeen(e.robot) + " by " + at(e.within));
        }
        break;
      case Kind::Recovery:
        if (!e.never && e.within >= 0 && t > e.within) {
          breakAt(i, e.within, fmt::format("no recovery ran on {} by {}", e.robot, at(e.within)));
        }
        break;
      case Kind::ClientFails:
        if (t > e.after + e.within) {
          breakAt(i, e.after + e.within,
                  fmt::format("the client of {} did not fail between {} and {}", e.channel,
                              at(e.after), at(e.after + e.within)));
        }
        break;
      case Kind::NodeStatus:
        if (!e.never && t >= e.at) {
          const NodeStatus s = run_.status(e.host, e.node_index);
          if (s == e.status) {
            pass(i, t);
          } else {
            breakAt(i, t, fmt::format("it was {} at {}", toString(s), at(t)));
          }
        }
        break;
      default:
        break;
    }
  }
  // Stop at the first broken expectation, or once every one has passed.
  return !broken_ && open_ > 0;
}

void ExpectationChecker::onEnd(double t) {
  for (std::size_t i = 0; i < file_.expectations.size(); ++i) {
    const Expectation& e = file_.expectations[i];
    if (outcomes_[i].state != State::Open) continue;
    switch (e.kind) {
      case Kind::Laps:
        breakAt(i, t, lapsSeen(e) + " when the run ended at " + at(t));
        break;
      case Kind::Reaches:
        breakAt(i, t, visitsSeen(e.robot) + " when the run ended at " + at(t));
        break;
      case Kind::Order:
        breakAt(i, t, visitsSeen(e.robot) + " when the run ended at " + at(t));
        break;
      case Kind::Clearance:
      case Kind::NodeStatus:
        pass(i, t);  // never closer / never in the status, to the end
        break;
      case Kind::Recovery:
        if (e.never) {
          pass(i, t);
        } else {
          breakAt(i, t,
                  fmt::format("no recovery ran on {} when the run ended at {}", e.robot, at(t)));
        }
        break;
      case Kind::ClientFails:
        breakAt(i, t, fmt::format("the run ended at {}, before the window closed", at(t)));
        break;
      case Kind::Root: {
        const NodeStatus s = run_.status(e.host, 0);
        if (s == e.status) {
          pass(i, t);
        } else {
          breakAt(i, t, fmt::format("it was {} when the run ended at {}", toString(s), at(t)));
        }
        break;
      }
    }
  }
}

}  // namespace canopy::sim_runner
