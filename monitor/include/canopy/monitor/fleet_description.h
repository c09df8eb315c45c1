#pragma once

/// What the page draws that does not change while a fleet runs, as the JSON the page reads
/// (docs/monitor.md, "fleet"): every host's tree from the bundle (each node's name, kind, parent,
/// label, ports, doc, expression source and where in the `.task` sources it comes from), the
/// channels, the map, the goals and the docks.
/// Live and report mode build it the same way.

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "canopy/format/bundle.h"
#include "canopy/format/tree_spec.h"
#include "canopy/sim/world.h"

namespace canopy::monitor {

/// The program's source texts, split into lines, by the path the manifest gives them.
using SourceLines = std::map<std::string, std::vector<std::string>, std::less<>>;

struct FleetDescription {
  std::string bundle_dir;
  format::BundleManifest manifest;
  /// By host, in the manifest's order; a host that serves nothing has an empty tree.
  std::vector<format::TreeSpec> trees;
  /// The world file, when it could be read.
  std::optional<sim::WorldConfig> world;
  std::vector<format::Pose2D> goals;  ///< The patrol's goals (the planner's `goals`).
  /// From the bundle's copies (format::loadBundleSource); a source without one is left out.
  SourceLines sources;
};

/// Reads the bundle's manifest, every host's tree and the bundle's copies of its sources, and
/// the world (a world or sources that do not read are left out, with the reason in
/// `warnings`). Throws format::BundleError.
FleetDescription loadFleetDescription(const std::string& bundle_dir, const std::string& world_path,
                                      std::vector<std::string>& warnings);

/// A value as JSON: numbers, booleans and strings as such, a duration as its text ("250ms"), a
/// pose as [x, y, yaw], an array as an array; an empty value is null.
nlohmann::json valueJson(const format::Value& value);
/// One host's tree: {"name", "role", "robot_type", "tick_ms", "nodes": [...]}. A node with an
/// origin has "at": {"file", "line", "column"}, and "text", its source line, when `sources`
/// has the file.
nlohmann::json hostJson(const format::BundleHost& host, const format::TreeSpec& tree,
                        const SourceLines& sources = {});
/// The occupancy grid as runs of blocked cells: {"origin", "resolution", "width", "height",
/// "runs": [[row, first, last], ...]}.
nlohmann::json mapJson(const sim::OccupancyGrid& grid);
/// {"hosts", "channels", "robots", "goals", "docks", "map"}; "map" is null without a world.
nlohmann::json fleetJson(const FleetDescription& fleet);

}  // namespace canopy::monitor
