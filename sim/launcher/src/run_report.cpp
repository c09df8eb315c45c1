#include "canopy/sim_launcher/run_report.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>

namespace canopy::sim_launcher {
namespace {

constexpr double kPixelsPerMetre = 60.0;
constexpr double kMargin = 20.0;
constexpr const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e",
                                    "#17becf", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22"};

const char* colour(std::size_t i) {
  return kColours[i % std::size(kColours)];
}

/// The robot's position at time `t` within one life, interpolated; nullopt when it was not on
/// the floor then.
std::optional<std::pair<double, double>> positionAt(const std::vector<TrajectoryPoint>& path,
                                                    double t) {
  const auto after = std::lower_bound(path.begin(), path.end(), t,
                                      [](const TrajectoryPoint& p, double v) { return p.t < v; });
  if (after == path.end()) return std::nullopt;
  if (after->t == t) return std::pair{after->x, after->y};
  if (after == path.begin()) return std::nullopt;
  const TrajectoryPoint& before = *(after - 1);
  if (before.life != after->life) return std::nullopt;
  const double f = (t - before.t) / (after->t - before.t);
  return std::pair{before.x + f * (after->x - before.x), before.y + f * (after->y - before.y)};
}

void nearest(const RobotRecord& a, const RobotRecord& b, Approach& best) {
  for (const TrajectoryPoint& p : a.trajectory) {
    const auto q = positionAt(b.trajectory, p.t);
    if (!q) continue;
    const double d = std::hypot(p.x - q->first, p.y - q->second);
    if (d < best.distance) {
      best.distance = d;
      best.t = p.t;
    }
  }
}

struct SvgFrame {
  double min_x, min_y, width_m, height_m;
  double px(double x) const { return kMargin + (x - min_x) * kPixelsPerMetre; }
  double py(double y) const { return kMargin + (min_y + height_m - y) * kPixelsPerMetre; }
};

SvgFrame frameOf(const RunReportInput& in) {
  if (in.map.width > 0) {
    return {in.map.origin_x, in.map.origin_y, in.map.width * in.map.resolution,
            in.map.height * in.map.resolution};
  }
  double lo_x = 0, lo_y = 0, hi_x = 1, hi_y = 1;
  for (const format::Pose2D& g : in.goals) {
    lo_x = std::min(lo_x, g.x - 1), lo_y = std::min(lo_y, g.y - 1);
    hi_x = std::max(hi_x, g.x + 1), hi_y = std::max(hi_y, g.y + 1);
  }
  return {lo_x, lo_y, hi_x - lo_x, hi_y - lo_y};
}

nlohmann::json round3(double v) {
  return std::round(v * 1000.0) / 1000.0;
}

std::string visitList(const RobotRecord& r) {
  std::string text;
  for (const GoalVisit& v : r.visits) {
    text += text.empty() ? "" : " ";
    text += v.goal >= 0 ? std::to_string(v.goal) : fmt::format("({:.2f},{:.2f})", v.x, v.y);
  }
  return text.empty() ? "none" : text;
}

}  // namespace

std::vector<Approach> closestApproaches(const std::vector<ReportRobot>& robots,
                                        const std::vector<RobotRecord>& records) {
  std::vector<Approach> out;
  for (std::size_t i = 0; i < records.size(); ++i) {
    for (std::size_t j = i + 1; j < records.size(); ++j) {
      Approach a{records[i].name, records[j].name, INFINITY, 0,
                 robots[i].radius + robots[j].radius};
      nearest(records[i], records[j], a);
      nearest(records[j], records[i], a);
      if (std::isfinite(a.distance)) out.push_back(a);
    }
  }
  return out;
}

bool visitsInOrder(const std::vector<GoalVisit>& visits, std::size_t goal_count) {
  for (std::size_t i = 0; i < visits.size(); ++i) {
    if (visits[i].goal < 0) return false;
    if (i > 0 && static_cast<std::size_t>(visits[i].goal) !=
                     (static_cast<std::size_t>(visits[i - 1].goal) + 1) % goal_count) {
      return false;
    }
  }
  return true;
}

std::string trajectorySvg(const RunReportInput& in) {
  const SvgFrame f = frameOf(in);
  const double width = f.width_m * kPixelsPerMetre + 2 * kMargin;
  const double legend = 24.0 * static_cast<double>(in.robots.size()) + 30;
  const double height = f.height_m * kPixelsPerMetre + 2 * kMargin + legend;
  std::string s = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0f}\" height=\"{:.0f}\" "
      "viewBox=\"0 0 {:.0f} {:.0f}\" font-family=\"sans-serif\" font-size=\"13\">\n"
      "<title>canopy sim: {}</title>\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
      width, height, width, height, in.program);
  // The map: each row's runs of blocked cells as one rectangle.
  s += "<g fill=\"#444\">\n";
  const double cell = in.map.resolution * kPixelsPerMetre;
  for (int y = 0; y < in.map.height; ++y) {
    for (int x = 0; x < in.map.width;) {
      if (!in.map.blocked[static_cast<std::size_t>(y) * in.map.width + x]) {
        ++x;
        continue;
      }
      int end = x;
      while (end < in.map.width && in.map.blocked[static_cast<std::size_t>(y) * in.map.width + end])
        ++end;
      s += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\"/>\n",
                       f.px(in.map.origin_x + x * in.map.resolution),
                       f.py(in.map.origin_y + (y + 1) * in.map.resolution), (end - x) * cell, cell);
      x = end;
    }
  }
  s += "</g>\n";
  for (const ReportObstacle& o : in.obstacles) {
    const std::string style =
        "fill=\"#ffb74d\" fill-opacity=\"0.5\" stroke=\"#e65100\" stroke-dasharray=\"4 3\"";
    if (o.disc) {
      s += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"{:.1f}\" {}/>\n", f.px(o.cx),
                       f.py(o.cy), o.radius * kPixelsPerMetre, style);
    } else {
      s += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" {}/>\n",
                       f.px(o.min_x), f.py(o.max_y), (o.max_x - o.min_x) * kPixelsPerMetre,
                       (o.max_y - o.min_y) * kPixelsPerMetre, style);
    }
    s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" fill=\"#e65100\">{}</text>\n",
                     f.px(o.disc ? o.cx : o.min_x), f.py(o.disc ? o.cy : o.min_y) + 14, o.id);
  }
  for (std::size_t i = 0; i < in.goals.size(); ++i) {
    const format::Pose2D& g = in.goals[i];
    s += fmt::format(
        "<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"14\" fill=\"none\" stroke=\"black\" "
        "stroke-width=\"2\"/>\n<text x=\"{:.1f}\" y=\"{:.1f}\" font-weight=\"bold\">G{}</text>\n",
        f.px(g.x), f.py(g.y), f.px(g.x) + 16, f.py(g.y) - 12, i);
  }
  for (std::size_t i = 0; i < in.robots.size() && i < in.records.size(); ++i) {
    const ReportRobot& robot = in.robots[i];
    const RobotRecord& r = in.records[i];
    s += fmt::format(
        "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"10\" height=\"10\" fill=\"{}\"/>\n"
        "<text x=\"{:.1f}\" y=\"{:.1f}\" fill=\"{}\" font-size=\"11\">dock {}</text>\n",
        f.px(robot.dock.x) - 5, f.py(robot.dock.y) - 5, colour(i), f.px(robot.dock.x) + 7,
        f.py(robot.dock.y) + 14, colour(i), robot.name);
    std::string points;
    int life = -1;
    auto flush = [&] {
      if (!points.empty()) {
        s += fmt::format(
            "<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"2\" stroke-opacity=\"0.8\" "
            "points=\"{}\"/>\n",
            colour(i), points);
      }
      points.clear();
    };
    for (const TrajectoryPoint& p : r.trajectory) {
      if (p.life != life) flush();
      life = p.life;
      points += fmt::format("{:.1f},{:.1f} ", f.px(p.x), f.py(p.y));
    }
    flush();
    if (!r.trajectory.empty()) {
      const TrajectoryPoint& end = r.trajectory.back();
      s += fmt::format(
          "<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"{:.1f}\" fill=\"{}\" fill-opacity=\"0.6\" "
          "stroke=\"black\"/>\n",
          f.px(end.x), f.py(end.y), robot.radius * kPixelsPerMetre, colour(i));
    }
  }
  // The legend, under the map.
  double y = f.height_m * kPixelsPerMetre + 2 * kMargin + 10;
  const std::string pace = in.virtual_time ? fmt::format("on virtual time, seed {}", in.seed)
                                           : fmt::format("at {}×", in.speed);
  s += fmt::format("<text x=\"{:.0f}\" y=\"{:.0f}\">{} — {:.1f} s simulated {} ({}){}</text>\n",
                   kMargin, y + 4, in.program, in.sim_seconds, pace, in.stop_reason,
                   in.goals.empty() ? "" : fmt::format(", goals G0–G{}", in.goals.size() - 1));
  for (std::size_t i = 0; i < in.records.size(); ++i) {
    y += 24;
    const RobotRecord& r = in.records[i];
    s += fmt::format(
        "<line x1=\"{:.0f}\" y1=\"{:.0f}\" x2=\"{:.0f}\" y2=\"{:.0f}\" stroke=\"{}\" "
        "stroke-width=\"4\"/>\n<text x=\"{:.0f}\" y=\"{:.0f}\">{}: {}{:.1f} m, goals "
        "{}</text>\n",
        kMargin, y, kMargin + 30, y, colour(i), kMargin + 40, y + 4, r.name,
        in.goals.empty() ? "" : fmt::format("{} laps, ", r.laps), r.distance, visitList(r));
  }
  s += "</svg>\n";
  return s;
}

std::string summaryJson(const RunReportInput& in) {
  nlohmann::json j;
  j["program"] = in.program;
  j["world"] = in.world;
  j["scenario"] = in.scenario;
  j["bundle"] = in.bundle;
  if (in.virtual_time) {
    j["runner"] = "canopy test";
    j["seed"] = in.seed;
  } else {
    j["runner"] = "canopy sim";
    j["speed"] = in.speed;
  }
  j["laps_target"] = in.laps_target;
  j["stop_reason"] = in.stop_reason;
  j["sim_time_s"] = round3(in.sim_seconds);
  if (!in.virtual_time) {
    j["wall_time_s"] = round3(in.wall_seconds);
    j["discovery"] = in.discovery.empty() ? "multicast" : in.discovery;
    j["startup_s"] = round3(in.startup_seconds);
  }
  j["goals"] = nlohmann::json::array();
  for (const format::Pose2D& g : in.goals) j["goals"].push_back({g.x, g.y, g.yaw});
  nlohmann::json robots = nlohmann::json::object();
  for (std::size_t i = 0; i < in.records.size(); ++i) {
    const RobotRecord& r = in.records[i];
    nlohmann::json visits = nlohmann::json::array();
    nlohmann::json order = nlohmann::json::array();
    for (const GoalVisit& v : r.visits) {
      visits.push_back(
          {{"t", round3(v.t)}, {"goal", v.goal}, {"x", round3(v.x)}, {"y", round3(v.y)}});
      order.push_back(v.goal);
    }
    nlohmann::json trajectory = nlohmann::json::array();
    for (const TrajectoryPoint& p : r.trajectory) {
      trajectory.push_back({round3(p.t), round3(p.x), round3(p.y), p.life});
    }
    int recoveries = 0;
    for (const RecoveryRun& run : in.recoveries) recoveries += run.robot == r.name;
    robots[r.name] = {{"goals_reached", order},
                      {"visits", visits},
                      {"in_order", visitsInOrder(r.visits, in.goals.size())},
                      {"laps", r.laps},
                      {"distance_m", round3(r.distance)},
                      {"battery_end", round3(r.last.battery)},
                      {"radius", i < in.robots.size() ? in.robots[i].radius : 0.0},
                      {"lives", r.lives},
                      {"powered_at_end", r.powered},
                      {"recoveries", recoveries},
                      {"telemetry",
                       {{"samples", r.samples},
                        {"lag_mean_s", round3(r.samples ? r.lag_sum / r.samples : 0.0)},
                        {"lag_max_s", round3(r.lag_max)}}},
                      {"trajectory", trajectory}};
  }
  j["robots"] = robots;
  j["recoveries"] = nlohmann::json::array();
  for (const RecoveryRun& r : in.recoveries) {
    std::vector<double> action_times;
    for (double t : r.action_times) action_times.push_back(round3(t));
    j["recoveries"].push_back({{"robot", r.robot},
                               {"kind", r.kind},
                               {"node", r.node},
                               {"start", round3(r.start)},
                               {"end", round3(r.end)},
                               {"trigger", r.trigger},
                               {"actions", r.actions},
                               {"action_times", action_times},
                               {"result", r.result},
                               {"retried", r.retried},
                               {"retry_result", r.retry_result}});
  }
  j["client_failures"] = nlohmann::json::array();
  for (const ClientFailure& c : in.client_failures) {
    j["client_failures"].push_back({{"robot", c.robot},
                                    {"channel", c.channel},
                                    {"node", c.node},
                                    {"start", round3(c.start)},
                                    {"t", round3(c.t)}});
  }
  j["closest_approach"] = nlohmann::json::array();
  for (const Approach& a : closestApproaches(in.robots, in.records)) {
    j["closest_approach"].push_back({{"a", a.a},
                                     {"b", a.b},
                                     {"distance", round3(a.distance)},
                                     {"t", round3(a.t)},
                                     {"min_allowed", round3(a.min_allowed)}});
  }
  j["events"] = nlohmann::json::array();
  for (const RobotEvent& e : in.events) {
    j["events"].push_back({{"t", round3(e.t)}, {"robot", e.robot}, {"event", e.text}});
  }
  j["processes"] = nlohmann::json::array();
  for (const ProcessOutcome& p : in.processes) {
    j["processes"].push_back({{"host", p.host},
                              {"exit", p.exit},
                              {"logs", p.logs},
                              {"cpu_s", round3(p.cpu_seconds)},
                              {"max_rss_mb", round3(static_cast<double>(p.max_rss_kb) / 1024.0)},
                              {"killed_at_stop", p.killed_at_stop}});
  }
  return j.dump(2) + "\n";
}

std::string summaryText(const RunReportInput& in) {
  std::string s =
      fmt::format("{} {}\n", in.virtual_time ? "canopy test" : "canopy sim", in.program);
  s += fmt::format("  world {}{}\n", in.world,
                   in.scenario.empty() ? "" : ", scenario " + in.scenario);
  if (in.virtual_time) {
    s += fmt::format(
        "  stopped: {} after {:.1f} s simulated (in process, virtual time, seed {})\n\n",
        in.stop_reason, in.sim_seconds, in.seed);
  } else {
    s += fmt::format("  stopped: {} after {:.1f} s simulated ({:.1f} s wall, speed {})\n\n",
                     in.stop_reason, in.sim_seconds, in.wall_seconds, in.speed);
  }
  s += "Goals reached, in order:\n";
  for (std::size_t i = 0; i < in.records.size(); ++i) {
    const RobotRecord& r = in.records[i];
    // Laps and their order mean something only for a patrol (`const goals: Pose2D[]`).
    const bool patrol = !in.goals.empty();
    s += fmt::format("  {:<6} {}{:6.1f} m  battery {:3.0f}%  goals: {}{}{}\n", r.name,
                     patrol ? fmt::format("{} laps  ", r.laps) : "", r.distance,
                     r.last.battery * 100, visitList(r),
                     !patrol || visitsInOrder(r.visits, in.goals.size()) ? "" : "  (NOT in order)",
                     r.lives > 1 ? fmt::format("  ({} agent starts)", r.lives) : "");
  }
  s += "\nRecoveries:\n";
  if (in.recoveries.empty()) s += "  none\n";
  for (const RecoveryRun& r : in.recoveries) {
    const std::string actions = actionSummaryText(r);
    s += fmt::format(
        "  {:7.1f} s  {:<6} {} after {}: {} -> {}{}\n", r.start, r.robot, r.kind,
        r.trigger.empty() ? "?" : r.trigger, actions.empty() ? "nothing" : actions, r.result,
        r.retried
            ? fmt::format(", retried: {}", r.retry_result.empty() ? "running" : r.retry_result)
            : "");
  }
  s += "\nPlanner's action clients that failed:\n";
  if (in.client_failures.empty()) s += "  none\n";
  for (const ClientFailure& c : in.client_failures) {
    s += fmt::format("  {:7.1f} s  {} (goal sent at {:.1f} s)\n", c.t, c.channel, c.start);
  }
  s += "\nClosest approach:\n";
  for (const Approach& a : closestApproaches(in.robots, in.records)) {
    s += fmt::format("  {}-{}: {:.2f} m at {:.1f} s (radii sum {:.2f} m){}\n", a.a, a.b, a.distance,
                     a.t, a.min_allowed, a.distance < a.min_allowed ? "  COLLISION" : "");
  }
  if (in.virtual_time) return s;
  s += fmt::format("\nProcesses (discovery: {}; all ready {:.1f} s after the first start):\n",
                   in.discovery.empty() ? "multicast" : in.discovery, in.startup_seconds);
  std::vector<std::string> killed;
  for (const ProcessOutcome& p : in.processes) {
    s += fmt::format("  {:<6} {:<16} cpu {:6.2f} s  peak rss {:5.1f} MB{}\n", p.host, p.exit,
                     p.cpu_seconds, static_cast<double>(p.max_rss_kb) / 1024.0,
                     p.killed_at_stop ? "  (killed: no exit after SIGINT)" : "");
    if (p.killed_at_stop) killed.push_back(p.host);
  }
  if (!killed.empty()) {
    s += fmt::format("  {} did not stop on SIGINT in time and were killed: {}\n", killed.size(),
                     fmt::join(killed, ", "));
  }
  return s;
}

std::string eventLog(const RunReportInput& in) {
  std::string s;
  for (const RobotEvent& e : in.events)
    s += fmt::format("{:10.3f}  {:<6} {}\n", e.t, e.robot, e.text);
  return s;
}

void writeRunReport(const std::string& dir, const RunReportInput& input) {
  const std::pair<const char*, std::string> files[] = {
      {"trajectories.svg", trajectorySvg(input)},
      {"summary.json", summaryJson(input)},
      {"summary.txt", summaryText(input)},
      {"events.log", eventLog(input)},
  };
  for (const auto& [name, text] : files) {
    const std::string path = dir + "/" + name;
    std::ofstream out(path, std::ios::binary);
    if (!(out << text)) throw std::runtime_error("cannot write " + path);
  }
}

}  // namespace canopy::sim_launcher
