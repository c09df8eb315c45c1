// canopy_dds_peer: the robot side of the DDS protocol tests, run as its own process.
//
//   canopy_dds_peer server DOMAIN CHANNEL SCRIPT [DIGEST]
//       Runs a server tree (ServerRoot > Sequence(ScriptedAction SCRIPT, store target in pose))
//       on CHANNEL and prints "ready", then "start N" / "halt N" whenever the scripted action is
//       started or halted (N counts them), until it is killed. With DIGEST the server has the
//       contract {DIGEST, command (pose), state (pose)}.
// Both use the discovery server CANOPY_DDS_DISCOVERY_SERVER (ip:port) when it is set.
//   canopy_dds_peer planner DOMAIN CHANNEL X Y
//       A planner tree whose root is an ActionClient on CHANNEL with the command Pose2D{X, Y, 0}:
//       prints "ready" once the server is matched, ticks until the root ends, prints
//       "done success X Y" / "done failure" (X Y: the pose the server returned) and exits 0.

#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "canopy/dds/participant.h"
#include "canopy/engine/clock.h"
#include "canopy/engine/registry.h"
#include "canopy/engine/testing/scripted_nodes.h"
#include "canopy/engine/tree.h"
#include "canopy/format/tree_spec.h"

namespace {

using namespace canopy;
using namespace std::chrono_literals;

// CANOPY_DDS_DISCOVERY_SERVER=ip:port makes the peer a client of that discovery server.
dds::ParticipantOptions participantOptions(const char* domain) {
  dds::ParticipantOptions o;
  o.domain_id = static_cast<std::uint32_t>(std::stoul(domain));
  o.name = "canopy_dds_peer";
  if (const char* server = std::getenv("CANOPY_DDS_DISCOVERY_SERVER")) o.discovery_server = server;

  return o;
}

int serve(const char* domain, const std::string& channel, const std::string& script,
          const char* digest) {
  dds::DdsParticipant participant(participantOptions(domain));
  dds::ChannelContract contract;
  if (digest) {
    const format::ValueType pose{format::BaseType::Pose2D, false};
    contract = {std::stoull(digest, nullptr, 0), {pose}, {pose}};
  }
  auto endpoint = participant.makeServer(channel, contract);
  engine::ChannelDirectory directory;
  directory.addServer(channel, *endpoint);
  engine::NodeRegistry registry;
  engine::testing::registerScriptedNodes(registry);
  format::TreeBuilder b("robot");
  b.slot("target", format::Pose2D{}).slot("pose", format::Pose2D{});
  b.channel(channel, format::ChannelRole::Server, {"target"}, {"pose"});
  b.serverRoot("serve", channel)
      .sequence("navigate")
      .user("drive", "ScriptedAction", {{"script", "\"" + script + "\""}})
      .script("arrive", "load target; store pose")
      .end();
  engine::TreeOptions options;
  options.registry = &registry;
  options.channels = &directory;
  engine::Tree tree(b.build(), options);
  const auto drive = static_cast<std::uint32_t>(tree.find("serve/navigate/drive"));
  fmt::print("ready\n");
  std::fflush(stdout);
  std::int64_t starts = 0, halts = 0;
  for (;;) {
    tree.tickOnce();
    const auto* c = engine::testing::scriptCounters(tree, drive);
    if (c->starts != starts) fmt::print("start {}\n", starts = c->starts);
    if (c->halts != halts) fmt::print("halt {}\n", halts = c->halts);
    std::fflush(stdout);
    tree.wakeSignal().waitUntil(std::chrono::steady_clock::now() + 20ms);
  }
}

int plan(const char* domain, const std::string& channel, const char* x, const char* y) {
  dds::DdsParticipant participant(participantOptions(domain));
  auto endpoint = participant.makeClient(channel);
  engine::ChannelDirectory directory;
  directory.addClient(channel, *endpoint);
  engine::NodeRegistry registry;
  format::TreeBuilder b("planner");
  b.slot("goal", format::Pose2D{std::stod(x), std::stod(y), 0}).slot("pose", format::Pose2D{});
  b.channel(channel, format::ChannelRole::Client, {"goal"}, {"pose"});
  b.actionClient("go", channel);
  engine::TreeOptions options;
  options.registry = &registry;
  options.channels = &directory;
  engine::Tree tree(b.build(), options);
  if (!endpoint->waitForServer(10s)) return 1;
  fmt::print("ready\n");
  std::fflush(stdout);
  for (;;) {
    const format::NodeStatus s = tree.tickOnce();
    if (s == format::NodeStatus::Success) {
      const auto& pose = tree.blackboard().get<format::Pose2D>("pose");
      fmt::print("done success {} {}\n", pose.x, pose.y);
      return 0;
    }
    if (s != format::NodeStatus::Running) {
      fmt::print("done failure\n");
      return 0;
    }
    tree.wakeSignal().waitUntil(std::chrono::steady_clock::now() + 20ms);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  try {
    if (mode == "server" && (argc == 5 || argc == 6)) {
      return serve(argv[2], argv[3], argv[4], argc == 6 ? argv[5] : nullptr);
    }
    if (mode == "planner" && argc == 6) return plan(argv[2], argv[3], argv[4], argv[5]);

  } catch (const std::exception& e) {
    fmt::print(stderr, "canopy_dds_peer: {}\n", e.what());
    return 2;
  }
  fmt::print(stderr,
             "usage: canopy_dds_peer server DOMAIN CHANNEL SCRIPT [DIGEST]\n"
             "       canopy_dds_peer planner DOMAIN CHANNEL X Y\n");
  return 2;
}
