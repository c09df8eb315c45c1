// canopy-agent: one host of a bundle as its own process, the program a robot runs. It links
// the engine, the format, the transport and the agent only: no compiler, ANTLR or OMPL.

#include <CLI/CLI.hpp>

#include "canopy/agent/command_line.h"
#include "canopy/format/version.h"

int main(int argc, char** argv) {
  CLI::App app("Run one host of a bundle (the planner or a robot) over DDS", "canopy-agent");
  app.set_version_flag("--version", "canopy-agent " CANOPY_VERSION);
  const auto run = canopy::agent::addCommandLine(&app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return run();
}
