#include "canopy/sim/map_loader.h"

#include <gtest/gtest.h>

#include "sim_test_support.h"

namespace canopy::sim {
namespace {

using test::ScratchDir;
using test::sourcePath;

const std::string kGoodYaml =
    "image: m.pgm\nresolution: 0.1\norigin: [1.0, 2.0, 0.0]\nnegate: 0\n"
    "occupied_thresh: 0.65\nfree_thresh: 0.196\n";

/// A 3x2 P5 image: top row white, black, grey(205); bottom row white, white, black.
std::string smallPgm() {
  std::string s = "P5\n# comment\n3 2\n255\n";
  for (const int v : {254, 0, 205, 254, 254, 0}) s.push_back(static_cast<char>(v));
  return s;
}

/// Expects loadMap(yaml) to throw a MapError containing every one of `parts`.
void expectMapError(const std::string& yaml, std::initializer_list<std::string> parts) {
  try {
    loadMap(yaml);
    FAIL() << "no error for " << yaml;
  } catch (const MapError& e) {
    for (const auto& part : parts)
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos)
          << "'" << e.what() << "' lacks '" << part << "'";
  }
}

TEST(MapLoader, ReadsTheLabMap) {
  const OccupancyGrid grid = loadMap(sourcePath("examples/maps/lab.yaml"));
  EXPECT_EQ(grid.width(), 200);
  EXPECT_EQ(grid.height(), 120);
  EXPECT_DOUBLE_EQ(grid.resolution(), 0.05);
  // The patrol's goals are free; the walls and the table are not.
  for (const auto& [x, y] : {std::pair{1.0, 1.0}, {9.0, 1.0}, {9.0, 5.0}, {1.0, 5.0}}) {
    EXPECT_TRUE(grid.isFree(grid.cellAt({x, y}))) << x << ", " << y;
  }
  EXPECT_EQ(grid.value(grid.cellAt({0.02, 3.0})), kOccupied);
  EXPECT_EQ(grid.value(grid.cellAt({5.0, 3.0})), kOccupied);
}

TEST(MapLoader, ImageRowsTopFirstAndTrinaryThresholds) {
  ScratchDir dir;
  dir.write("m.pgm", smallPgm());
  const OccupancyGrid g = loadMap(dir.write("m.yaml", kGoodYaml));
  ASSERT_EQ(g.width(), 3);
  ASSERT_EQ(g.height(), 2);
  EXPECT_EQ(g.value({0, 1}), kFree);
  EXPECT_EQ(g.value({1, 1}), kOccupied);
  EXPECT_EQ(g.value({2, 1}), kUnknown);
  EXPECT_EQ(g.value({2, 0}), kOccupied);
  EXPECT_EQ(g.cellAt({1.05, 2.05}), (Cell{0, 0}));
  EXPECT_TRUE(g.cellCenter({1, 1}).isApprox(Eigen::Vector2d(1.15, 2.15)));
}

TEST(MapLoader, NegateScaleAndAsciiPgm) {
  ScratchDir dir;
  dir.write("m.pgm", "P2\n3 1\n15\n0 15 8\n");
  const std::string negate = kGoodYaml;
  auto yaml = negate;
  yaml.replace(yaml.find("negate: 0"), 9, "negate: 1");
  const OccupancyGrid n = loadMap(dir.write("n.yaml", yaml + "mode: scale\n"));
  EXPECT_EQ(n.value({0, 0}), kFree);
  EXPECT_EQ(n.value({1, 0}), kOccupied);
  EXPECT_GT(n.value({2, 0}), 0);  // a probability in scale mode
  EXPECT_LT(n.value({2, 0}), kOccupied);
  const OccupancyGrid t = loadMap(dir.write("t.yaml", kGoodYaml));
  EXPECT_EQ(t.value({0, 0}), kOccupied);
  EXPECT_EQ(t.value({1, 0}), kFree);
  EXPECT_EQ(t.value({2, 0}), kUnknown);
}

TEST(MapLoader, EveryBadYamlIsAClearError) {
  ScratchDir dir;
  dir.write("m.pgm", smallPgm());
  const auto with = [&](const std::string& name, const std::string& text) {
    return dir.write(name, text);
  };
  const auto without = [&](const std::string& key) {
    std::string text;
    std::istringstream in(kGoodYaml);
    for (std::string line; std::getline(in, line);) {
      if (line.rfind(key + ":", 0) != 0) text += line + "\n";
    }
    return text;
  };
  expectMapError(dir.path("none.yaml"), {"none.yaml", "cannot read"});
  expectMapError(with("syntax.yaml", "image: [m.pgm\n"), {"syntax.yaml", "invalid YAML"});
  expectMapError(with("list.yaml", "- 1\n- 2\n"), {"list.yaml", "expected a mapping"});
  for (const char* key : {"image", "resolution", "origin", "occupied_thresh", "free_thresh"}) {
    expectMapError(with(std::string("no_") + key + ".yaml", without(key)), {key, "missing"});
  }
  expectMapError(with("res0.yaml", without("resolution") + "resolution: 0\n"),
                 {"res0.yaml", "resolution", "positive"});
  expectMapError(with("resx.yaml", without("resolution") + "resolution: fine\n"),
                 {"resolution", "number"});
  expectMapError(with("origin2.yaml", without("origin") + "origin: [1, 2]\n"),
                 {"origin", "3 numbers"});
  expectMapError(with("yaw.yaml", without("origin") + "origin: [0, 0, 0.5]\n"),
                 {"yaw.yaml", "origin", "rotated"});
  expectMapError(with("occ.yaml", without("occupied_thresh") + "occupied_thresh: 1.5\n"),
                 {"occupied_thresh", "between 0 and 1"});
  expectMapError(with("order.yaml", without("free_thresh") + "free_thresh: 0.9\n"),
                 {"free_thresh", "below occupied_thresh"});
  expectMapError(with("neg.yaml", without("negate") + "negate: maybe\n"), {"negate", "maybe"});
  expectMapError(with("raw.yaml", kGoodYaml + "mode: raw\n"), {"mode", "'raw' is not supported"});
  expectMapError(with("typo.yaml", kGoodYaml + "resolutoin: 0.1\n"),
                 {"typo.yaml", "resolutoin", "unknown key"});
  expectMapError(with("noimg.yaml", without("image") + "image: gone.pgm\n"),
                 {"gone.pgm", "cannot read"});
}

TEST(MapLoader, EveryBadPgmIsAClearError) {
  ScratchDir dir;
  const auto pgm = [&](const std::string& content) {
    dir.write("m.pgm", content);
    return dir.write("m.yaml", kGoodYaml);
  };
  expectMapError(pgm("P6\n3 2\n255\n"), {"m.pgm", "not a PGM", "P6"});
  expectMapError(pgm("P5\n3 2\n65535\n"), {"m.pgm", "16-bit"});
  expectMapError(pgm("P5\n3 2\n255\nab"), {"m.pgm", "truncated", "2 of 6"});
  expectMapError(pgm("P5\n3 x\n255\n"), {"m.pgm", "height", "'x'"});
  expectMapError(pgm("P5\n0 2\n255\n"), {"m.pgm", "width"});
  expectMapError(pgm("P5\n3"), {"m.pgm", "truncated header"});
  expectMapError(pgm("P2\n2 1\n15\n3 16\n"), {"m.pgm", "above maxval"});
  expectMapError(pgm("P2\n2 1\n15\n3 z\n"), {"m.pgm", "bad pixel"});
  expectMapError(pgm("P2\n2 2\n15\n3 4 5\n"), {"m.pgm", "truncated", "3 of 4"});
  expectMapError(pgm(""), {"m.pgm", "not a PGM"});
}

}  // namespace
}  // namespace canopy::sim
