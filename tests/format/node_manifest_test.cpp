#include "canopy/format/node_manifest.h"

#include <gtest/gtest.h>

#include "canopy/engine/registry.h"
#include "canopy/engine/testing/scripted_nodes.h"

namespace canopy::format {
namespace {

using namespace std::chrono_literals;

NodeManifest sample() {
  NodeManifest m;
  ManifestNode move{"MoveTo",
                    ManifestNode::Kind::Action,
                    true,
                    ManifestNode::Placement::Robot,
                    "Drive to a pose.",
                    "libnav.so",
                    {}};
  move.ports.push_back({"goal",
                        ManifestPort::Direction::Input,
                        {BaseType::Pose2D, false},
                        "",
                        "target",
                        Value(Pose2D{1.0, 2.0, 0.5})});
  move.ports.push_back({"timeout",
                        ManifestPort::Direction::Input,
                        {BaseType::Duration, false},
                        "",
                        "give up after",
                        Value(Duration{1500us})});
  move.ports.push_back(
      {"path", ManifestPort::Direction::Output, {BaseType::Opaque, false}, "Path", "the plan", {}});
  move.ports.push_back({"weights",
                        ManifestPort::Direction::InOut,
                        {BaseType::Float, true},
                        "",
                        "",
                        Value(std::vector<double>{0.5, 2.0})});
  m.nodes.push_back(std::move(move));
  m.builtins.push_back({"Parallel",
                        "control",
                        2,
                        -1,
                        "Runs every child.",
                        {{"success", "int", -1, "successes needed"}}});
  return m;
}

TEST(NodeManifest, WhatIsWrittenReadsBackTheSame) {
  const NodeManifest m = sample();
  const std::string text = writeNodeManifest(m);
  EXPECT_EQ(readNodeManifest(text, "nodes.json"), m);
  EXPECT_EQ(writeNodeManifest(readNodeManifest(text, "nodes.json")), text);
  EXPECT_NE(text.find(R"("default": 1500000)"), std::string::npos) << text;
  EXPECT_NE(text.find(R"("opaque_type": "Path")"), std::string::npos) << text;
}

TEST(NodeManifest, TheRegistrysManifestIsOne) {
  engine::NodeRegistry registry;
  engine::testing::registerScriptedNodes(registry);
  const NodeManifest read = readNodeManifest(registry.manifestJson(), "nodes.json");
  EXPECT_EQ(read, registry.manifest());
  EXPECT_FALSE(read.nodes.empty());
  EXPECT_FALSE(read.builtins.empty());
}

std::string errorOf(const std::string& text) {
  try {
    readNodeManifest(text, "nodes.json");
  } catch (const NodeManifestError& e) {
    return e.what();
  }
  return "no error";
}

TEST(NodeManifest, ABadManifestSaysWhereAndWhat) {
  EXPECT_EQ(errorOf("[1]"),
            "nodes.json: not a JSON object (write a node manifest with `canopy nodes`)");
  EXPECT_EQ(errorOf(R"({"canopy_manifest": 2, "nodes": []})"),
            "nodes.json: not a canopy node manifest of version 1 (\"canopy_manifest\": 1; write "
            "one with `canopy nodes`)");
  const auto with_port = [](const std::string& port) {
    return R"({"canopy_manifest": 1, "nodes": [{"name": "MoveTo", "kind": "action",
      "stateful": true, "placement": "robot", "description": "", "source": "program",
      "ports": [)" +
           port + "]}]}";
  };
  EXPECT_EQ(errorOf(with_port(R"({"name": "goal", "direction": "input", "type": "flaot",
                                 "description": ""})")),
            "nodes.json: nodes[0] (MoveTo): ports[0] (goal): \"type\": \"flaot\" is not a type "
            "(bool, int, float, string, duration, pose or opaque; [] for arrays)");
  EXPECT_EQ(errorOf(with_port(R"({"name": "goal", "direction": "in", "type": "int",
                                 "description": ""})")),
            "nodes.json: nodes[0] (MoveTo): ports[0] (goal): \"direction\": \"in\" is not "
            "\"input\", \"output\" or \"inout\"");
  EXPECT_EQ(
      errorOf(with_port(R"({"name": "goal", "direction": "input", "type": "int",
                                 "description": "", "default": "three"})")),
      "nodes.json: nodes[0] (MoveTo): ports[0] (goal): \"default\": \"three\" is not of type int");
  EXPECT_EQ(errorOf(with_port(R"({"name": "goal", "direction": "input", "type": "pose"})")),
            "nodes.json: nodes[0] (MoveTo): ports[0] (goal): \"description\" is missing");
  EXPECT_EQ(errorOf(R"({"canopy_manifest": 1, "nodes": [{"name": "X", "kind": "action"}]})"),
            "nodes.json: nodes[0] (X): \"stateful\" is missing");
}

}  // namespace
}  // namespace canopy::format
