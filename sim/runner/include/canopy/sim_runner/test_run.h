#pragma once

/// One `canopy test` file run to its verdict, and the JUnit XML of a set of them.

#include <optional>
#include <string>
#include <vector>

#include "canopy/engine/registry.h"
#include "canopy/sim_runner/test_file.h"

namespace canopy::sim_runner {

struct TestResult {
  std::string path;
  std::string name;
  enum class Verdict { Passed, Failed, Error };
  Verdict verdict = Verdict::Error;
  double sim_seconds = 0;
  double wall_seconds = 0;
  std::string stop_reason;
  /// Failed: the broken expectation, where it is written, when it broke and what was seen;
  /// Error: the diagnostics, rendered.
  std::string message;
  std::string report_dir;
  /// Warnings of a test that ran (a scenario event after the run's end), rendered.
  std::string warnings;
};

/// Checks `file` against the compiled `bundle`, runs it and decides it; writes the run report
/// into `report_dir` (which exists). `seed_override` replaces the file's seed when not empty.
TestResult runTest(TestFile file, const std::string& bundle, const std::string& report_dir,
                   const engine::NodeRegistry& registry,
                   std::optional<std::uint32_t> seed_override);

/// JUnit XML (one testsuite) for CI.
std::string junitXml(const std::vector<TestResult>& results);

}  // namespace canopy::sim_runner
