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

#include "canopy/runtime/registry.h"
#include "canopy/runtime/remote_channel.h"
#include "canopy/runtime/robot_directory.h"
#include "canopy/runtime/testing/scripted_nodes.h"
#include "canopy/runtime/tree.h"
#include "canopy/runtime/tree_format.h"

namespace rt = canopy::runtime;

namespace {

const rt::NodeRegistry& registry() {
  static const rt::NodeRegistry* r = [] {
    auto* out = new rt::NodeRegistry;  // lives as long as the process
    rt::testing::registerScriptedNodes(*out);
    return out;
  }();
  return *r;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  rt::TreeSpec spec;
  try {
    spec = rt::readTree(text);
  } catch (const rt::SpecError&) {
    return 0;  // refused, with a message: the expected answer to most inputs
  }
  // What the reader accepted, the writer writes back faithfully: the text reads back to a spec
  // that writes the same text (compared as text, since a NaN constant is unequal to itself).
  const std::string written = rt::writeTree(spec);
  if (rt::writeTree(rt::readTree(written)) != written) std::abort();

  std::vector<std::unique_ptr<rt::InProcessActionChannel>> channels;
  rt::ChannelDirectory directory;
  for (const rt::ChannelSpec& ch : spec.channels) {
    channels.push_back(std::make_unique<rt::InProcessActionChannel>(ch.name));
    if (ch.role == rt::ChannelRole::Client) {
      directory.addClient(ch.name, channels.back()->client());
    } else {
      directory.addServer(ch.name, channels.back()->server());
    }
  }
  rt::InProcessFleet fleet;
  rt::MockClock clock;
  rt::TreeOptions options;
  options.robots = &fleet.directory();
  options.channel_factory = &fleet;
  options.registry = &registry();
  options.clock = &clock;
  options.channels = &directory;
  options.on_diagnostic = [](const rt::RuntimeDiagnostic&) {};
  std::unique_ptr<rt::Tree> tree;
  try {
    tree = std::make_unique<rt::Tree>(spec, options);
  } catch (const rt::LoadError&) {
    return 0;  // e.g. a user node type the registry does not have
  }
  for (int i = 0; i < 16; ++i) {
    for (const rt::NodeSpec& n : spec.nodes) {
      if (n.kind != rt::NodeKind::ForEach) continue;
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
