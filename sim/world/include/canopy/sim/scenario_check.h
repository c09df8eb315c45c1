#pragma once

/// A scenario checked against its world, as a program is checked: every event's robot is one of
/// the world's, an obstacle is removed only while present, a robot is powered off only while on
/// and on only while off, and (when the run's end is known) no event comes after it. Codes and
/// examples: docs/simulator.md.

#include <chrono>
#include <string>
#include <vector>

#include "canopy/sim/diagnostics.h"
#include "canopy/sim/world.h"

namespace canopy::sim {

/// No end known: no event is late.
constexpr std::chrono::nanoseconds kNoRunEnd = std::chrono::nanoseconds::max();

/// Every problem of `scenario` against `world`'s robots, sorted by position: errors (S0001-S0005)
/// and, for an event after `run_end` (simulated time since the clock's origin), a warning
/// (S0006). loadWorld raises the errors at load time (DiagnosticError); `canopy sim` and
/// `canopy test`, which know the run's end, call this for the warnings.
/// `planner`, when given, may be switched off and on as well (canopy test runs it in process).
std::vector<Diagnostic> checkScenario(const WorldConfig& world, const Scenario& scenario,
                                      std::chrono::nanoseconds run_end = kNoRunEnd,
                                      const std::string& planner = {});

}  // namespace canopy::sim
