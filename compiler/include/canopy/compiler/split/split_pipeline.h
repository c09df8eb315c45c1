#pragma once
/// The split stages after `check`, in order (each a pass named after its class):
///
///   instantiate   Instantiate     trees instantiated per robot binding
///   assign-hosts  HostAssignment  every node gets its host (read-only)
///   check-split   SplitChecks     E0400, E0401, W0004 (read-only)
///   split         SplitPass       one tree per host, joined by channels
///
/// `canopy check` runs the stages up to check-split, `--emit=split` all four.

#include <memory>

#include "canopy/compiler/sema/sema.h"
#include "canopy/compiler/split/split_ir.h"
#include "canopy/compiler/syntax/diagnostics.h"

namespace canopy::split {

enum class SplitStage : std::uint8_t { CheckSplit, Split };

/// Runs the split stages up to `last` over a checked program (sema found no
/// errors and `program.mainTree` is set). Returns null when a stage reported
/// an error, or when `last` is CheckSplit.
std::unique_ptr<SplitProgram> runSplitStages(const Program& program, DiagnosticEngine& diags,
                                             SplitStage last);

}  // namespace canopy::split
