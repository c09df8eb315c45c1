#include "canopy/sim_runner/test_run.h"

#include <fmt/format.h>

#include <chrono>
#include <fstream>
#include <sstream>

#include "canopy/format/xml.h"
#include "canopy/sim/diagnostics.h"
#include "canopy/sim/scenario_check.h"
#include "canopy/sim_launcher/trace_analysis.h"
#include "canopy/sim_runner/expectations.h"
#include "canopy/sim_runner/fleet_run.h"

namespace canopy::sim_runner {
namespace {

std::string readAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TestSubject subjectOf(const FleetRun& run) {
  TestSubject s;
  s.robots = run.robots();
  s.hosts = run.hosts();
  s.goal_count = run.goals().size();
  s.channels = run.clientChannels();
  for (const std::string& h : s.hosts) {
    s.node_paths.emplace_back(h, run.nodePaths(h));
    if (h == s.hosts.back()) continue;
    std::vector<std::string> paths;
    const std::vector<std::string>& all = s.node_paths.back().second;
    for (const sim_launcher::RecoveryNode& rn : sim_launcher::recoveryNodes(*run.tree(h))) {
      paths.push_back(all[rn.node]);
    }
    s.recoveries.emplace_back(h, std::move(paths));
  }
  return s;
}

}  // namespace

TestResult runTest(TestFile file, const std::string& bundle, const std::string& report_dir,
                   const engine::NodeRegistry& registry,
                   std::optional<std::uint32_t> seed_override) {
  const auto began = std::chrono::steady_clock::now();
  TestResult result;
  result.path = file.path;
  result.name = file.name;
  result.report_dir = report_dir;
  if (seed_override) file.seed = *seed_override;
  FleetRunOptions o;
  o.bundle = bundle;
  o.program = file.program;
  o.world = file.world;
  o.scenario = file.scenario;
  o.scenario_path = file.scenario_path;
  o.report_dir = report_dir;
  o.seed = file.seed;
  o.duration = file.duration;
  o.laps = file.laps;
  o.registry = &registry;
  std::unique_ptr<FleetRun> run;
  try {
    run = std::make_unique<FleetRun>(o);
  } catch (const std::exception& e) {
    result.message = fmt::format("{}: error: {}\n", file.path, e.what());
    return result;
  }
  std::vector<TestDiagnostic> diags;
  const bool expectations_ok = checkTestFile(file, subjectOf(*run), diags);
  const std::string source = readAll(file.path);
  for (const TestDiagnostic& d : diags) result.message += renderDiagnostic(d, source);
  // The scenario against the world, as `canopy sim` checks it, and the run's end.
  bool scenario_ok = true;
  if (file.scenario) {
    const auto end = std::chrono::duration_cast<std::chrono::nanoseconds>(
        std::chrono::duration<double>(file.duration));
    for (const sim::Diagnostic& d :
         sim::checkScenario(run->world(), *file.scenario, end, run->hosts().back())) {
      scenario_ok &= d.severity != sim::Severity::Error;
      (d.severity == sim::Severity::Error ? result.message : result.warnings) +=
          sim::renderDiagnostic(d);
    }
  }
  if (!expectations_ok || !scenario_ok) return result;
  ExpectationChecker checker(file, *run);
  try {
    result.stop_reason = run->run(&checker);
  } catch (const std::exception& e) {
    result.message = fmt::format("{}: error: the run failed: {}\n", file.path, e.what());
    return result;
  }
  result.sim_seconds = run->now();
  result.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  const int broken = checker.firstBroken();
  if (broken < 0) {
    result.verdict = TestResult::Verdict::Passed;
    return result;
  }
  const Expectation& e = file.expectations[static_cast<std::size_t>(broken)];
  const Outcome& out = checker.outcomes()[static_cast<std::size_t>(broken)];
  result.verdict = TestResult::Verdict::Failed;
  result.message = fmt::format(
      "{}:{}:{}: expectation broken at {:.1f} s simulated: {}\n"
      "  seen: {}\n"
      "  seed: {}\n"
      "  report: {}/summary.txt\n"
      "  picture: {}/trajectories.svg\n"
      "  at that moment: canopy trace --at {:.3f}s {}/*.trace\n",
      file.path, e.pos.line, e.pos.column, out.t, e.text, out.seen, file.seed, report_dir,
      report_dir, out.t, report_dir);
  result.message += fmt::format("  canopy monitor --report {} --at {:.3f}\n", report_dir, out.t);
  return result;
}

std::string junitXml(const std::vector<TestResult>& results) {
  int failures = 0, errors = 0;
  double time = 0;
  for (const TestResult& r : results) {
    failures += r.verdict == TestResult::Verdict::Failed;
    errors += r.verdict == TestResult::Verdict::Error;
    time += r.wall_seconds;
  }
  std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  out += fmt::format(
      "<testsuite name=\"canopy test\" tests=\"{}\" failures=\"{}\" errors=\"{}\" "
      "time=\"{:.3f}\">\n",
      results.size(), failures, errors, time);
  for (const TestResult& r : results) {
    out += fmt::format("  <testcase classname=\"{}\" name=\"{}\" time=\"{:.3f}\"",
                       format::xmlEscape(r.path), format::xmlEscape(r.name), r.wall_seconds);
    if (r.verdict == TestResult::Verdict::Passed) {
      out += "/>\n";
      continue;
    }
    const char* tag = r.verdict == TestResult::Verdict::Failed ? "failure" : "error";
    const std::string first = r.message.substr(0, r.message.find('\n'));
    out += fmt::format(">\n    <{} message=\"{}\">{}</{}>\n  </testcase>\n", tag,
                       format::xmlEscape(first), format::xmlEscape(r.message), tag);
  }
  out += "</testsuite>\n";
  return out;
}

}  // namespace canopy::sim_runner
