#pragma once

/// `canopy agent`: one host of a bundle as its own process (docs/agents.md). The agent loads the
/// bundle (or an open robot type's tree for a robot that joins by name), sets the HostContext,
/// loads node plugins, makes one DDS participant and an endpoint per channel, announces itself
/// on the presence topic, builds the tree and ticks it with a TickLoop at the host's period.
///
/// It prints exactly one line `canopy-agent: ready host=NAME` on stdout once its endpoints
/// exist; diagnostics go to stderr prefixed `canopy-agent[NAME]: `.
///
/// Presence decides who may work together: a second live agent for the same host is refused
/// (the newer one exits 2, the older one logs and keeps running), and a robot whose bundle
/// differs from the planner's is refused with a message saying which side is stale. A robot
/// ticks its tree only after it has seen a planner of the same bundle, so a refused robot never
/// accepts a goal.

#include "canopy/agent/agent_options.h"

namespace canopy::agent {

/// Runs until the planner's root finishes or the agent is signalled (SIGINT/SIGTERM: running
/// goals are cancelled, participants deleted). Returns the exit status: 0 success or a clean
/// shutdown, 1 the planner's root failed, 2 bad options, a bad bundle or a refusal.
int runAgent(const AgentOptions& options);

}  // namespace canopy::agent
