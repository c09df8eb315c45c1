#include "canopy/compiler/split/split_pipeline.h"

#include "canopy/compiler/split/host_assignment.h"
#include "canopy/compiler/split/instantiate.h"
#include "canopy/compiler/split/split_checks.h"
#include "canopy/compiler/split/split_pass.h"

namespace canopy::split {

std::unique_ptr<SplitProgram> runSplitStages(const Program& program, DiagnosticEngine& diags,
                                             SplitStage last) {
  if (!program.main_tree) return nullptr;
  auto split = std::make_unique<SplitProgram>();
  Instantiate(program).run(*split);
  HostAssignment hosts(*split);
  SplitChecks(*split, hosts, diags).run();
  if (diags.hasErrors() || last == SplitStage::CheckSplit) return nullptr;
  SplitPass(*split, hosts).run();
  return split;
}

}  // namespace canopy::split
