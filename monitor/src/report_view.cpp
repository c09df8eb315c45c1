#include "canopy/monitor/report_view.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace canopy::monitor {

namespace fs = std::filesystem;

namespace {

constexpr std::size_t kEventTail = 60;

nlohmann::json readSummary(const fs::path& dir) {
  const fs::path file = dir / "summary.json";
  std::ifstream in(file);
  if (!in)
    throw std::runtime_error(fmt::format("{}: not a run report (no summary.json)", dir.string()));
  std::stringstream text;
  text << in.rdbuf();
  try {
    return nlohmann::json::parse(text.str());
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(fmt::format("{}: {}", file.string(), e.what()));
  }
}

std::vector<std::string> traceFiles(const fs::path& dir) {
  std::vector<std::string> files;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().extension() == ".trace") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

/// The run's bundle: `canopy sim` copies it into the report (bundle/); `canopy test` compiles
/// each program once into the run's bundles/<stem>-<n>/, beside the tests' reports, and its
/// summary says only "bundle" (so that a report's bytes do not depend on where it ran).
std::string findBundle(const fs::path& dir, const nlohmann::json& summary) {
  const std::string named = summary.value("bundle", std::string());
  for (const fs::path& p : {dir / "bundle", dir / named, fs::path(named)}) {
    if (!named.empty() && fs::exists(p / "manifest.json")) return p.string();
  }
  const std::string program = summary.value("program", std::string());
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir.parent_path() / "bundles", ec)) {
    try {
      const format::BundleManifest m = format::loadManifest(e.path());
      for (const format::BundleSource& source : m.sources) {
        if (fs::path(source.path).filename() == fs::path(program).filename()) {
          return e.path().string();
        }
      }
    } catch (const std::exception&) {
      continue;  // Not a bundle.
    }
  }
  throw std::runtime_error(
      fmt::format("{}: the run's bundle is neither in bundle/ nor in ../bundles/", dir.string()));
}

double seconds(format::Duration d) {
  return static_cast<double>(d.count()) / 1e9;
}

/// The pose on a trajectory of [t, x, y, life] points at time t: interpolated between the two
/// points around t, heading along the motion; null before the first point.
nlohmann::json poseAt(const nlohmann::json& trajectory, double t) {
  if (!trajectory.is_array() || trajectory.empty()) return nullptr;
  const auto time = [&](std::size_t i) { return trajectory[i][0].get<double>(); };
  if (t < time(0)) return nullptr;
  std::size_t lo = 0, hi = trajectory.size() - 1;
  if (t >= time(hi)) {
    lo = hi;
  } else {
    while (hi - lo > 1) {
      const std::size_t mid = (lo + hi) / 2;
      (time(mid) <= t ? lo : hi) = mid;
    }
  }
  const nlohmann::json& a = trajectory[lo];
  const nlohmann::json& b = trajectory[std::min(lo + 1, trajectory.size() - 1)];
  const double ta = a[0].get<double>(), tb = b[0].get<double>();
  const double f = tb > ta ? std::clamp((t - ta) / (tb - ta), 0.0, 1.0) : 0.0;
  const double ax = a[1].get<double>(), ay = a[2].get<double>();
  const double bx = b[1].get<double>(), by = b[2].get<double>();
  // The heading of the last stretch the robot actually moved along.
  double yaw = 0;
  for (std::size_t i = lo + 1; i-- > 0;) {
    const nlohmann::json& p = trajectory[i];
    const nlohmann::json& q = trajectory[std::min(i + 1, trajectory.size() - 1)];
    const double dx = q[1].get<double>() - p[1].get<double>();
    const double dy = q[2].get<double>() - p[2].get<double>();
    if (std::hypot(dx, dy) > 1e-4) {
      yaw = std::atan2(dy, dx);
      break;
    }
  }
  return {{"x", ax + (bx - ax) * f}, {"y", ay + (by - ay) * f}, {"yaw", yaw}};
}

/// A channel's command and status at `time` from the transition logs' message records: the
/// last command its client sent and the last reply its server sent (the logs keep the kinds and
/// goal ids, not the values).
nlohmann::json channelsAt(const engine::TraceSet& traces, format::Duration time) {
  static constexpr const char* kReplies[] = {"ACCEPTED", "REJECTED", "RUNNING", "SUCCEEDED",
                                             "FAILED",   "CANCELED", "SKIPPED", "SERVER LOST"};
  nlohmann::json channels = nlohmann::json::object();
  for (const engine::TraceMessage& m : traces.messages()) {
    if (m.time > time) continue;
    const engine::TraceHost& host = traces.hosts()[m.host];
    if (m.channel >= host.channels.size()) continue;
    nlohmann::json& c = channels[host.channels[m.channel]];
    if (!c.is_object()) c = {{"command", nullptr}, {"state", nullptr}, {"status", nullptr}};
    const std::uint64_t goal = m.goal_id & 0xFFFFFFFFu;
    if (m.event == engine::MessageEvent::SentCommand) {
      c["command"] = {{"kind", m.kind == 0 ? "START" : "CANCEL"}, {"goal", goal}};
    } else if (m.event == engine::MessageEvent::SentReply && m.kind < std::size(kReplies)) {
      c["status"] = fmt::format("{} (goal {})", kReplies[m.kind], goal);
    }
  }
  return channels;
}

}  // namespace

ReportView::ReportView(const std::string& dir_text) {
  const fs::path dir(dir_text);
  summary_ = readSummary(dir);
  const FleetDescription fleet = loadFleetDescription(
      findBundle(dir, summary_), summary_.value("world", std::string()), warnings_);
  traces_ = engine::TraceSet::load(traceFiles(dir));
  for (const std::string& w : traces_.warnings()) warnings_.push_back(w);

  std::vector<format::Duration> first(traces_.hosts().size(), format::Duration::max());
  for (const engine::TraceRecord& r : traces_.records()) {
    first[r.host] = std::min(first[r.host], r.time);
  }
  for (std::size_t h = 0; h < traces_.hosts().size(); ++h) {
    const std::string& name = traces_.hosts()[h].name;
    auto it =
        std::find_if(lives_.begin(), lives_.end(), [&](const auto& l) { return l.first == name; });
    if (it == lives_.end()) it = lives_.insert(lives_.end(), {name, {}});
    it->second.push_back({static_cast<int>(h), first[h]});
  }
  for (auto& [name, lives] : lives_) {
    std::stable_sort(lives.begin(), lives.end(),
                     [](const Life& a, const Life& b) { return a.first < b.first; });
  }

  fleet_ = fleetJson(fleet);
  // A host's log must describe the bundle's tree, node for node, for its letters to colour it.
  for (const nlohmann::json& host : fleet_["hosts"]) {
    const std::string name = host["name"];
    const int h = traces_.findHost(name);
    if (h >= 0 && traces_.hosts()[h].paths.size() != host["nodes"].size()) {
      warnings_.push_back(fmt::format("{}: its transition log has {} nodes, the bundle's tree {}",
                                      name, traces_.hosts()[h].paths.size(), host["nodes"].size()));
    }
  }
  fleet_["type"] = "fleet";
  fleet_["mode"] = "report";
  fleet_["version"] = 1;
  fleet_["report"] = dir.string();
  fleet_["program"] = summary_.value("program", std::string());
  fleet_["runner"] = summary_.value("runner", std::string());
  double end = summary_.value("sim_time_s", 0.0);
  for (const engine::TraceRecord& r : traces_.records()) end = std::max(end, seconds(r.time));
  fleet_["duration"] = end;
  nlohmann::json trajectories = nlohmann::json::object();
  if (summary_.contains("robots") && summary_["robots"].is_object()) {
    for (const auto& [robot, record] : summary_["robots"].items()) {
      trajectories[robot] = record.value("trajectory", nlohmann::json::array());
    }
  }
  fleet_["trajectories"] = trajectories;
  fleet_["events"] = summary_.value("events", nlohmann::json::array());
  fleet_["warnings"] = warnings_;
}

std::string ReportView::letters(const std::vector<format::NodeStatus>& state) const {
  std::string out;
  out.reserve(state.size());
  for (const format::NodeStatus s : state) out += format::statusLetter(s);
  return out;
}

nlohmann::json ReportView::treeStateAt(const std::string& host, format::Duration time) const {
  const auto it =
      std::find_if(lives_.begin(), lives_.end(), [&](const auto& l) { return l.first == host; });
  if (it == lives_.end()) return nullptr;
  // The life that had begun by `time`: the last one whose first record is not later.
  const Life* life = &it->second.front();
  for (const Life& l : it->second) {
    if (l.first <= time) life = &l;
  }
  const int h = life->trace_host;
  const engine::TraceHost& trace = traces_.hosts()[h];
  nlohmann::json instances = nlohmann::json::array();
  for (std::size_t k = 0; k < trace.instances.size(); ++k) {
    const auto id = static_cast<std::uint16_t>(k + 1);
    // Started by `time`, as TraceSet::formatState decides it.
    bool started = false;
    for (const engine::TraceRecord& r : traces_.records()) {
      if (r.host != h) continue;
      if (r.time > time) break;
      if (r.instance == id) started = true;
      if (started) break;
    }
    if (!started) continue;
    instances.push_back({{"foreach", trace.instances[k].foreach_node},
                         {"robot", trace.instances[k].robot},
                         {"status", letters(traces_.stateAt(h, time, id))}});
  }
  return {{"status", letters(traces_.stateAt(h, time))}, {"instances", instances}};
}

nlohmann::json ReportView::stateAt(format::Duration time) const {
  const double t = seconds(time);
  nlohmann::json trees = nlohmann::json::object();
  for (const auto& [host, lives] : lives_) trees[host] = treeStateAt(host, time);
  nlohmann::json robots = nlohmann::json::object();
  for (const auto& [robot, trajectory] : fleet_["trajectories"].items()) {
    robots[robot] = poseAt(trajectory, t);
  }
  nlohmann::json events = nlohmann::json::array();
  const nlohmann::json& all = fleet_["events"];
  std::size_t upto = 0;
  while (upto < all.size() && all[upto].value("t", 0.0) <= t) ++upto;
  for (std::size_t i = upto > kEventTail ? upto - kEventTail : 0; i < upto; ++i) {
    nlohmann::json e = all[i];
    e["seq"] = i;
    events.push_back(std::move(e));
  }
  return {{"type", "state"}, {"version", 1},     {"t", t},
          {"trees", trees},  {"robots", robots}, {"channels", channelsAt(traces_, time)},
          {"events", events}};
}

}  // namespace canopy::monitor
