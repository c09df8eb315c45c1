// canopy_differential: generates random programs and checks that the split preserves their
// meaning (docs/semantics.md, "Split equivalence"). Prints the seed, the program and both
// event sequences for every case that differs.
//
//   canopy_differential --first 1 --count 1000     cases with seeds 1..1000
//   canopy_differential --seed 4711 --verbose      rerun one case and show its traces
//   canopy_differential --seed 4711 --print        print the split and unsplit program
//   --compare-variables                            also compare the planner variables' final
//                                                  values (not part of split equivalence)
//   --shared-robots --unwritten-outputs --remote-skipped --aliased-arguments
//   --array-arguments                              let the generator produce the shapes the
//                                                  split gets wrong (see the README)

#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "canopy/engine/testing/scripted_nodes.h"
#include "differential.h"
#include "program_generator.h"

namespace fs = std::filesystem;
using namespace canopy::differential;

int main(int argc, char** argv) {
  std::uint64_t first = 1;
  std::uint64_t count = 100;
  bool verbose = false, print = false, variables = false;
  GeneratorOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::uint64_t {
      if (i + 1 >= argc) {
        std::cerr << arg << " needs a number\n";
        std::exit(2);
      }
      return std::stoull(argv[++i]);
    };
    if (arg == "--seed") {
      first = value();
      count = 1;
    } else if (arg == "--first") {
      first = value();
    } else if (arg == "--count") {
      count = value();
    } else if (arg == "--verbose") {
      verbose = true;
    } else if (arg == "--print") {
      print = true;
    } else if (arg == "--shared-robots") {
      options.one_robot_per_branch = false;
    } else if (arg == "--unwritten-outputs") {
      options.templates_write_outputs = false;
    } else if (arg == "--compare-variables") {
      variables = true;
    } else if (arg == "--remote-skipped") {
      options.remote_skipped = true;
    } else if (arg == "--aliased-arguments") {
      options.aliased_arguments = true;
    } else if (arg == "--array-arguments") {
      options.array_arguments = true;
    } else {
      std::cerr << "usage: canopy_differential [--seed N | --first N --count C] [--verbose] "
                   "[--print] [--shared-robots] [--unwritten-outputs] [--remote-skipped] "
                   "[--aliased-arguments] [--array-arguments] [--compare-variables]\n";
      return 2;
    }
  }

  const fs::path manifest =
      fs::temp_directory_path() / fmt::format("canopy_differential_nodes_{}.json", ::getpid());
  std::ofstream(manifest) << canopy::engine::testing::scriptedNodesManifest();

  const auto start = std::chrono::steady_clock::now();
  std::uint64_t failures = 0, skipped = 0;
  for (std::uint64_t seed = first; seed < first + count; ++seed) {
    const GeneratedProgram program = generateProgram(seed, options);
    if (print) {
      fmt::print("{}\n{}", program.split_source, program.unsplit_source);
      continue;
    }
    const CaseOutcome outcome = checkProgram(program, manifest.string(), verbose, variables);
    if (outcome.skipped) ++skipped;
    if (!outcome.ok) ++failures;
    if (!outcome.ok || verbose) fmt::print("{}\n", outcome.report);
  }
  fs::remove(manifest);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fmt::print(
      "canopy_differential: {} cases (seeds {}..{}), {} differ, {} skipped (the unsplit "
      "program did not finish), {:.1f} s\n",
      count, first, first + count - 1, failures, skipped, seconds);
  return failures == 0 && skipped * 20 <= count ? 0 : 1;
}
