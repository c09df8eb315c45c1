#pragma once

/// The agent's command line (docs/agents.md), defined once: `canopy-agent` is this on its own,
/// `canopy agent` is this as a subcommand of `canopy`.

#include <CLI/CLI.hpp>
#include <functional>

namespace canopy::agent {

/// Declares the agent's options on `cmd` and returns what runs the host once `cmd` has parsed
/// them; it returns the exit status (docs/agents.md: 0, 1 or 2).
std::function<int()> addCommandLine(CLI::App* cmd);

}  // namespace canopy::agent
