// `canopy agent`: the agent's own command line (canopy/agent/command_line.h) as a subcommand.

#include "canopy/agent/command_line.h"
#include "commands.h"

namespace canopy::cli {

Command addAgent(CLI::App& app) {
  return agent::addCommandLine(
      app.add_subcommand("agent", "Run one host of a bundle (the planner or a robot) over DDS"));
}

}  // namespace canopy::cli
