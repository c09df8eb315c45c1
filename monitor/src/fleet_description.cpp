#include "canopy/monitor/fleet_description.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <type_traits>

#include "canopy/format/duration.h"
#include "canopy/format/node_kind.h"
#include "canopy/sim_launcher/report_inputs.h"
#include "canopy/sim_launcher/trace_analysis.h"

namespace canopy::monitor {

namespace {

nlohmann::json poseJson(const format::Pose2D& p) {
  return nlohmann::json::array({p.x, p.y, p.yaw});
}

template <class T>
nlohmann::json scalarJson(const T& v) {
  if constexpr (std::is_same_v<T, format::Duration>) {
    return format::formatDuration(v);
  } else if constexpr (std::is_same_v<T, format::Pose2D>) {
    return poseJson(v);
  } else if constexpr (std::is_same_v<T, double>) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  } else {
    return v;
  }
}

/// A source line for the page: without its line end, and cut at 240 bytes (on a UTF-8
/// character boundary).
std::string pageLine(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  constexpr std::size_t kMax = 240;
  if (line.size() <= kMax) return std::string(line);
  std::size_t cut = kMax;
  while (cut > 0 && (static_cast<unsigned char>(line[cut]) & 0xC0) == 0x80) --cut;
  return std::string(line.substr(0, cut)) + "...";
}

nlohmann::json originJson(const format::TreeSpec& tree, std::uint32_t i,
                          const SourceLines& sources) {
  if (i >= tree.origins.size() || tree.origins[i].line == 0) return nullptr;
  const format::NodeOrigin& o = tree.origins[i];
  const std::string& file = tree.sources.at(o.file);
  nlohmann::json at = {{"file", file}, {"line", o.line}, {"column", o.column}};
  if (const auto it = sources.find(file); it != sources.end() && o.line <= it->second.size()) {
    at["text"] = it->second[o.line - 1];
  }
  return at;
}

nlohmann::json nodeJson(const format::TreeSpec& tree, std::uint32_t i,
                        const std::vector<std::int32_t>& parents, const SourceLines& sources) {
  const format::NodeSpec& n = tree.nodes[i];
  nlohmann::json node = {{"name", n.name},
                         {"kind", format::kindInfo(n.kind).name},
                         {"parent", parents[i]},
                         {"label", sim_launcher::leafText(n)}};
  if (!n.doc().empty()) node["doc"] = n.doc();
  if (nlohmann::json at = originJson(tree, i, sources); !at.is_null()) node["at"] = std::move(at);
  if (!n.userType().empty()) node["type"] = n.userType();
  if (n.expression >= 0 && static_cast<std::size_t>(n.expression) < tree.expressions.size()) {
    const std::string& source = tree.expressions[n.expression].source;
    if (!source.empty()) node["source"] = source;
  }
  if (n.channel >= 0 && static_cast<std::size_t>(n.channel) < tree.channels.size()) {
    node["channel"] = tree.channels[n.channel].name;
  }
  if (!n.ports().empty()) {
    nlohmann::json ports = nlohmann::json::array();
    for (const format::PortBinding& p : n.ports()) {
      if (p.slot >= 0 && static_cast<std::size_t>(p.slot) < tree.blackboard.slots.size()) {
        ports.push_back({{"port", p.port}, {"slot", tree.blackboard.slots[p.slot].name}});
      } else {
        ports.push_back({{"port", p.port}, {"value", valueJson(p.constant)}});
      }
    }
    node["ports"] = ports;
  }
  return node;
}

}  // namespace

nlohmann::json valueJson(const format::Value& value) {
  return std::visit(
      [](const auto& v) -> nlohmann::json {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::monostate>) {
          return nullptr;
        } else if constexpr (std::is_same_v<T, std::vector<bool>>) {
          nlohmann::json a = nlohmann::json::array();
          for (const bool b : v) a.push_back(b);
          return a;
        } else if constexpr (requires { v.begin(); } && !std::is_same_v<T, std::string>) {
          nlohmann::json a = nlohmann::json::array();
          for (const auto& e : v) a.push_back(scalarJson(e));
          return a;
        } else {
          return scalarJson(v);
        }
      },
      value.storage());
}

nlohmann::json hostJson(const format::BundleHost& host, const format::TreeSpec& tree,
                        const SourceLines& sources) {
  std::vector<std::int32_t> parents(tree.nodes.size(), -1);
  for (std::uint32_t i = 0; i < tree.nodes.size(); ++i) {
    for (std::uint32_t c = i + 1; c < tree.nodes[i].end; c = tree.nodes[c].end) parents[c] = i;
  }
  nlohmann::json nodes = nlohmann::json::array();
  for (std::uint32_t i = 0; i < tree.nodes.size(); ++i)
    nodes.push_back(nodeJson(tree, i, parents, sources));
  return {{"name", host.name},
          {"role", host.kind},
          {"robot_type", host.robot_type},
          {"tick_ms", static_cast<double>(host.tick_period.count()) / 1e6},
          {"nodes", nodes}};
}

nlohmann::json mapJson(const sim::OccupancyGrid& grid) {
  nlohmann::json runs = nlohmann::json::array();
  const auto& values = grid.values();
  for (int y = 0; y < grid.height(); ++y) {
    int x = 0;
    while (x < grid.width()) {
      const auto at = [&](int cx) {
        return values[static_cast<std::size_t>(y) * static_cast<std::size_t>(grid.width()) +
                      static_cast<std::size_t>(cx)] != sim::kFree;
      };
      if (!at(x)) {
        ++x;
        continue;
      }
      const int first = x;
      while (x < grid.width() && at(x)) ++x;
      runs.push_back({y, first, x - 1});
    }
  }
  return {{"origin", {grid.origin().x(), grid.origin().y()}},
          {"resolution", grid.resolution()},
          {"width", grid.width()},
          {"height", grid.height()},
          {"runs", runs}};
}

FleetDescription loadFleetDescription(const std::string& bundle_dir, const std::string& world_path,
                                      std::vector<std::string>& warnings) {
  FleetDescription fleet;
  fleet.bundle_dir = bundle_dir;
  fleet.manifest = format::loadManifest(bundle_dir);
  for (const format::BundleHost& h : fleet.manifest.hosts) {
    fleet.trees.push_back(h.tree.empty() ? format::TreeSpec{}
                                         : format::loadBundle(bundle_dir, h.name).tree);
    if (h.kind == "planner" && fleet.goals.empty()) {
      fleet.goals = sim_launcher::patrolGoals(fleet.trees.back());
    }
  }
  std::vector<std::string> missing;
  for (std::size_t i = 0; i < fleet.manifest.sources.size(); ++i) {
    std::string why_not;
    const std::optional<std::string> text =
        format::loadBundleSource(bundle_dir, fleet.manifest, i, why_not);
    if (!text) {
      missing.push_back(why_not);
      continue;
    }
    std::vector<std::string>& lines = fleet.sources[fleet.manifest.sources[i].path];
    for (std::size_t at = 0; at <= text->size();) {
      const std::size_t end = std::min(text->find('\n', at), text->size());
      lines.push_back(pageLine(std::string_view(*text).substr(at, end - at)));
      at = end + 1;
    }
  }
  if (!missing.empty()) {
    warnings.push_back(
        fmt::format("the node panel shows positions without their source lines "
                    "for {} of {} sources: {}",
                    missing.size(), fleet.manifest.sources.size(), missing.front()));
  }
  if (!world_path.empty()) {
    try {
      fleet.world = sim::loadWorld(world_path);
    } catch (const std::exception& e) {
      warnings.push_back(std::string("the map is not shown: ") + e.what());
    }
  }
  return fleet;
}

nlohmann::json fleetJson(const FleetDescription& fleet) {
  nlohmann::json hosts = nlohmann::json::array();
  for (std::size_t i = 0; i < fleet.manifest.hosts.size(); ++i) {
    hosts.push_back(hostJson(fleet.manifest.hosts[i], fleet.trees[i], fleet.sources));
  }
  nlohmann::json channels = nlohmann::json::array();
  for (const format::BundleChannel& c : fleet.manifest.channels) {
    nlohmann::json command = nlohmann::json::array();
    for (const format::BundleField& f : c.command) command.push_back(f.name);
    nlohmann::json state = nlohmann::json::array();
    for (const format::BundleField& f : c.state) state.push_back(f.name);
    channels.push_back({{"name", c.name},
                        {"client", c.client},
                        {"server", c.server},
                        {"command", command},
                        {"state", state}});
  }
  nlohmann::json robots = nlohmann::json::array();
  nlohmann::json docks = nlohmann::json::object();
  for (const format::BundleHost& h : fleet.manifest.hosts) {
    if (h.kind != "robot") continue;
    double radius = 0.2;
    if (fleet.world) {
      if (auto it = fleet.world->robots.find(h.name); it != fleet.world->robots.end()) {
        radius = it->second.radius;
        const sim::Pose& d = it->second.dock;
        docks[h.name] = {d.x, d.y, d.yaw};
      }
    }
    robots.push_back({{"name", h.name}, {"type", h.robot_type}, {"radius", radius}});
  }
  nlohmann::json goals = nlohmann::json::array();
  for (const format::Pose2D& g : fleet.goals) goals.push_back(poseJson(g));
  return {{"hosts", hosts},
          {"channels", channels},
          {"robots", robots},
          {"goals", goals},
          {"docks", docks},
          {"map", fleet.world ? mapJson(fleet.world->map) : nlohmann::json(nullptr)}};
}

}  // namespace canopy::monitor
