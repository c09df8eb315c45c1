// The monitor's fleet description: each node of each host's tree says where in the program it
// comes from, with the source line's text, from the bundle's own copy of its sources.

#include "canopy/monitor/fleet_description.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "canopy/compiler/compilation.h"
#include "canopy/compiler/lower/bundle_writer.h"

namespace canopy::monitor {
namespace {

namespace fs = std::filesystem;

/// examples/patrol compiled into a fresh folder of this process.
fs::path patrolBundle(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("canopy_fleet_description_" + name + std::to_string(getpid()));
  fs::remove_all(dir);
  Compilation c;
  EXPECT_TRUE(c.parseFile(std::string(CANOPY_SOURCE_DIR) + "/examples/patrol/patrol.task"));
  c.check();
  const split::SplitProgram* program = c.split();
  EXPECT_NE(program, nullptr);
  if (program) {
    EXPECT_EQ(lower::writeBundle(lower::buildBundle(c, *program), dir.string()), "");
  }
  return dir;
}

const nlohmann::json* nodeNamed(const nlohmann::json& fleet, const std::string& host,
                                const std::string& name) {
  for (const nlohmann::json& h : fleet["hosts"]) {
    if (h["name"] != host) continue;
    for (const nlohmann::json& n : h["nodes"]) {
      if (n["name"] == name) return &n;
    }
  }
  return nullptr;
}

TEST(FleetDescription, ANodeShowsItsSourceLine) {
  const fs::path bundle = patrolBundle("line");
  std::vector<std::string> warnings;
  const FleetDescription fleet = loadFleetDescription(bundle.string(), "", warnings);
  EXPECT_TRUE(warnings.empty()) << warnings.front();
  const nlohmann::json json = fleetJson(fleet);
  // The planner's client for r1 is the call in Patrol's body; r1's server, that same call.
  for (const auto& [host, name] : {std::pair{"tpu", "navigate"}, std::pair{"r1", "navigate"}}) {
    const nlohmann::json* node = nodeNamed(json, host, name);
    ASSERT_NE(node, nullptr) << host << " " << name;
    ASSERT_TRUE(node->contains("at")) << node->dump();
    const nlohmann::json& at = (*node)["at"];
    EXPECT_EQ(at["file"], "patrol.task");
    EXPECT_GT(at["line"].get<int>(), 1);
    const std::string text = at["text"];
    EXPECT_EQ(text.substr(at["column"].get<std::size_t>() - 1, 11), "r.Navigate(") << text;
  }
  // A condition of std.nav is where the program calls it.
  const nlohmann::json* battery = nodeNamed(json, "r1", "IsBatteryLow");
  ASSERT_NE(battery, nullptr);
  EXPECT_NE((*battery)["at"]["text"].get<std::string>().find("IsBatteryLow"), std::string::npos);
  fs::remove_all(bundle);
}

TEST(FleetDescription, ASourceThatDiffersFromTheCompiledOneShowsNoText) {
  const fs::path bundle = patrolBundle("edited");
  // Someone edits the bundle's copy: its hash is no longer the manifest's.
  std::ofstream(bundle / "sources/2-patrol.task", std::ios::app) << "// edited\n";
  std::vector<std::string> warnings;
  const FleetDescription fleet = loadFleetDescription(bundle.string(), "", warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("is not the text `patrol.task` was compiled from"), std::string::npos)
      << warnings[0];
  const nlohmann::json json = fleetJson(fleet);
  const nlohmann::json* node = nodeNamed(json, "tpu", "navigate");
  ASSERT_NE(node, nullptr);
  EXPECT_EQ((*node)["at"]["file"], "patrol.task");  // the position stays, the text goes
  EXPECT_FALSE((*node)["at"].contains("text"));
  fs::remove_all(bundle);
}

}  // namespace
}  // namespace canopy::monitor
