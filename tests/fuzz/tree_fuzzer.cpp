// libFuzzer target for the runtime's side of a bundle: the input bytes are one host tree file
// (docs/bundle-format.md). readTree parses, checks and seals it; a spec it accepts must write
// back to text that reads back to the same spec, instantiate (the scripted test leaves, every
// channel on an in-process endpoint, an in-process fleet for `for each`, a mock clock) or be
// refused with a LoadError, and tick — while a robot of each ForEach's type joins, and later
// leaves — and halt. A SpecError or LoadError is the expected answer to bad input; any crash,
// sanitizer report, leak, hang or broken round trip is a bug.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "canopy/engine/registry.h"
#include "canopy/engine/remote_channel.h"
#include "canopy/engine/robot_directory.h"
#include "canopy/engine/testing/scripted_nodes.h"
#include "canopy/engine/tree.h"
#include "canopy/format/tree_format.h"
#include "canopy/transport/in_process.h"

namespace format = canopy::format;
namespace engine = canopy::engine;

namespace {

const engine::NodeRegistry& registry() {
  static const engine::NodeRegistry* r = [] {
    auto* out = new engine::NodeRegistry;  // lives as long as the process
    engine::testing::registerScriptedNodes(*out);
    return out;
  }();
  return *r;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  format::TreeSpec spec;
  try {
    spec = format::readTree(text);
  } catch (const format::SpecError&) {
    return 0;  // refused, with a message: the expected answer to most inputs
  }
  // What the reader accepted, the writer writes back faithfully: the text reads back to a spec
  // that writes the same text (compared as text, since a NaN constant is unequal to itself).
  const std::string written = format::writeTree(spec);
  if (format::writeTree(format::readTree(written)) != written) std::abort();

  std::vector<std::unique_ptr<canopy::transport::InProcessActionChannel>> channels;
  engine::ChannelDirectory directory;
  for (const format::ChannelSpec& ch : spec.channels) {
    channels.push_back(std::make_unique<canopy::transport::InProcessActionChannel>(ch.name));
    if (ch.role == format::ChannelRole::Client) {
      directory.addClient(ch.name, channels.back()->client());
    } else {
      directory.addServer(ch.name, channels.back()->server());
    }
  }
  canopy::transport::InProcessFleet fleet;
  engine::MockClock clock;
  engine::TreeOptions options;
  options.robots = &fleet.directory();
  options.channel_factory = &fleet;
  options.registry = &registry();
  options.clock = &clock;
  options.channels = &directory;
  options.on_diagnostic = [](const engine::RuntimeDiagnostic&) {};
  std::unique_ptr<engine::Tree> tree;
  try {
    tree = std::make_unique<engine::Tree>(spec, options);
  } catch (const engine::LoadError&) {
    return 0;  // e.g. a user node type the registry does not have
  }
  for (int i = 0; i < 16; ++i) {
    for (const format::NodeSpec& n : spec.nodes) {
      if (n.kind != format::NodeKind::ForEach) continue;
      if (i == 2) fleet.join(n.userType(), "t1");
      if (i == 4) fleet.join(n.userType(), "t2");
      if (i == 9) fleet.leave(n.userType(), "t1");
    }
    tree->tickOnce();
    clock.advance(std::chrono::milliseconds(7));
  }
  tree->halt();
  return 0;
}
