// `canopy test`: find the test files, compile each program once, run the tests in process on
// virtual time (canopy::sim_runner), `-j N` at a time, and print one line per test.

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "bundle_build.h"
#include "canopy/engine/registry.h"
#include "canopy/sim_runner/test_file.h"
#include "canopy/sim_runner/test_run.h"
#include "commands.h"

namespace canopy::cli {
namespace {

namespace fs = std::filesystem;
using sim_runner::TestResult;

constexpr const char* kSuffix = ".test.yaml";

bool isTestFile(const fs::path& p) {
  const std::string name = p.filename().string();
  return name.size() > std::string_view(kSuffix).size() && name.ends_with(kSuffix);
}

/// Every test file under the paths, each once, in path order.
std::vector<std::string> findTests(const std::vector<std::string>& paths, std::string& error) {
  std::vector<std::string> out;
  for (const std::string& p : paths) {
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) {
      out.push_back(fs::path(p).lexically_normal().string());
      continue;
    }
    if (!fs::is_directory(p, ec)) {
      error = fmt::format("no test file or folder `{}`", p);
      return {};
    }
    std::vector<std::string> found;
    for (auto it = fs::recursive_directory_iterator(p, ec); !ec && it != fs::end(it);
         it.increment(ec)) {
      if (it->is_regular_file() && isTestFile(it->path())) {
        found.push_back(it->path().lexically_normal().string());
      }
    }
    std::sort(found.begin(), found.end());
    out.insert(out.end(), found.begin(), found.end());
  }
  std::vector<std::string> unique;
  for (const std::string& t : out) {
    if (std::find(unique.begin(), unique.end(), t) == unique.end()) unique.push_back(t);
  }
  return unique;
}

std::string readAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A folder name for a test's report: its path with separators made safe.
std::string reportName(const std::string& test) {
  std::string name = test.substr(0, test.size() - std::string_view(kSuffix).size());
  for (char& c : name) {
    if (c == '/' || c == '.') c = '_';
  }
  while (name.starts_with("_")) name.erase(0, 1);
  return name;
}

struct Options {
  std::vector<std::string> paths;
  int jobs = 1;
  std::optional<std::uint32_t> seed;
  std::string filter, junit, report;
  std::vector<std::string> plugins;
  FrontEndOptions front_end;
};

int runTests(const Options& o) {
  std::string error;
  std::vector<std::string> files =
      findTests(o.paths.empty() ? std::vector<std::string>{"."} : o.paths, error);
  if (!error.empty()) {
    std::cerr << "canopy: error: " << error << '\n';
    return 2;
  }
  std::vector<sim_runner::TestFile> tests;
  std::vector<TestResult> results;
  int bad_files = 0;
  for (const std::string& f : files) {
    sim_runner::TestFile t;
    std::vector<sim_runner::TestDiagnostic> diags;
    const bool ok = sim_runner::readTestFile(f, t, diags);
    if (!o.filter.empty() && t.name.find(o.filter) == std::string::npos &&
        f.find(o.filter) == std::string::npos) {
      continue;
    }
    if (!ok) {
      const std::string source = readAll(f);
      for (const auto& d : diags) std::cerr << sim_runner::renderDiagnostic(d, source);
      ++bad_files;
      continue;
    }
    tests.push_back(std::move(t));
  }
  if (tests.empty() && bad_files == 0) {
    std::cerr << "canopy: error: no test files (*.test.yaml) found\n";
    return 2;
  }

  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  const std::string nav = ec ? std::string() : findBeside(exe, "sim/nav", kNavPlugin);
  if (nav.empty()) {
    std::cerr << "canopy: error: the simulator plugin " << kNavPlugin
              << " is not beside canopy; build the target canopy_nav_sim\n";
    return 2;
  }
  const std::string root = o.report.empty() ? newReportDir("test", "run") : o.report;
  fs::create_directories(root, ec);
  if (root.empty() || ec) {
    std::cerr << "canopy: error: cannot create the report folder `" << root << "`\n";
    return 2;
  }

  // One registry for every run: the simulator's nodes and the user plugins. The compiler reads
  // the user plugins' own manifest.
  engine::NodeRegistry registry;
  FrontEndOptions front_end = o.front_end;
  std::vector<std::string> user_plugins = o.plugins;
  for (const auto& t : tests) {
    for (const std::string& p : t.plugins) {
      if (std::find(user_plugins.begin(), user_plugins.end(), p) == user_plugins.end()) {
        user_plugins.push_back(p);
      }
    }
  }
  try {
    registry.loadPlugin(nav);
    if (!user_plugins.empty()) {
      engine::NodeRegistry declared;
      for (const std::string& p : user_plugins) {
        registry.loadPlugin(p);
        declared.loadPlugin(p);
      }
      const std::string manifest = (fs::path(root) / "user-nodes.json").string();
      declared.writeManifest(manifest);
      front_end.node_manifests.push_back(manifest);
    }
  } catch (const std::exception& e) {
    std::cerr << "canopy: error: " << e.what() << '\n';
    return 2;
  }

  // Each program once.
  std::map<std::string, std::string> bundles;  // program -> bundle folder ("" failed)
  for (const auto& t : tests) {
    if (bundles.contains(t.program)) continue;
    const std::string dir =
        (fs::path(root) / "bundles" /
         fmt::format("{}-{}", fs::path(t.program).stem().string(), bundles.size()))
            .string();
    bundles[t.program] = compileBundle(t.program, front_end, dir) == 0 ? dir : std::string();
  }

  results.resize(tests.size());
  std::vector<bool> done(tests.size(), false);
  std::mutex mutex;
  std::condition_variable finished;
  std::atomic<std::size_t> next{0};
  const auto worker = [&] {
    for (std::size_t i = next++; i < tests.size(); i = next++) {
      const sim_runner::TestFile& t = tests[i];
      const std::string dir = (fs::path(root) / reportName(t.path)).string();
      TestResult r;
      std::error_code made;
      fs::remove_all(dir, made);
      fs::create_directories(dir, made);
      if (bundles[t.program].empty()) {
        r.path = t.path;
        r.name = t.name;
        r.message = fmt::format("{}: error: the program {} does not compile\n", t.path, t.program);
      } else {
        r = sim_runner::runTest(t, bundles[t.program], dir, registry, o.seed);
      }
      std::lock_guard lock(mutex);
      results[i] = std::move(r);
      done[i] = true;
      finished.notify_all();
    }
  };
  const int jobs = std::max(1, std::min<int>(o.jobs, static_cast<int>(tests.size())));
  std::vector<std::thread> threads;
  for (int j = 0; j < jobs; ++j) threads.emplace_back(worker);
  int passed = 0, failed = 0, errors = 0;
  for (std::size_t i = 0; i < tests.size(); ++i) {
    std::unique_lock lock(mutex);
    finished.wait(lock, [&] { return done[i]; });
    const TestResult& r = results[i];
    std::cerr << r.warnings;
    switch (r.verdict) {
      case TestResult::Verdict::Passed:
        ++passed;
        std::cout << fmt::format("PASS  {}  ({:.1f} s simulated in {:.2f} s)\n", r.path,
                                 r.sim_seconds, r.wall_seconds);
        break;
      case TestResult::Verdict::Failed:
        ++failed;
        std::cout << fmt::format("FAIL  {}  ({:.1f} s simulated in {:.2f} s)\n{}", r.path,
                                 r.sim_seconds, r.wall_seconds, r.message);
        break;
      case TestResult::Verdict::Error:
        ++errors;
        std::cout << fmt::format("ERROR {}\n", r.path);
        std::cerr << r.message;
        break;
    }
    std::cout.flush();
  }
  for (std::thread& t : threads) t.join();
  errors += bad_files;
  std::cout << fmt::format("{} passed, {} failed{}; reports in {}\n", passed, failed,
                           errors ? fmt::format(", {} not run (errors)", errors) : "", root);
  if (!o.junit.empty()) {
    std::ofstream out(o.junit);
    out << sim_runner::junitXml(results);
    if (!out) {
      std::cerr << "canopy: error: cannot write " << o.junit << '\n';
      return 2;
    }
  }
  if (errors > 0) return 2;
  return failed > 0 ? 1 : 0;
}

}  // namespace

Command addTest(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "test", "Run a fleet program's tests in process, on virtual time, deterministically");
  cmd->footer(
      "Runs every test file (*.test.yaml, docs/testing.md) under the given files and folders.\n"
      "Each test names a program, a world, scenario events, a duration and expectations; its\n"
      "fleet runs in this process on virtual time (no DDS, no sleeping, OMPL bounded by\n"
      "iterations), so a test gives the same result and the same report on every run. A\n"
      "test stops at its first broken expectation, or once every expectation has passed.\n"
      "Prints one line per test; a failure shows the broken expectation, when it broke, what\n"
      "was seen instead and the report. Exit status: 0 all passed, 1 a test failed, 2 a test\n"
      "file, program or world has errors.\n"
      "Example:\n"
      "  canopy test examples/patrol\n"
      "  canopy test -j2 --junit results.xml examples");
  auto o = std::make_shared<Options>();
  cmd->add_option("paths", o->paths, "Test files or folders to search (default: .)");
  cmd->add_option("-j,--jobs", o->jobs, "Tests run at a time")->check(CLI::Range(1, 256));
  cmd->add_option("--seed", o->seed, "Every test's seed, instead of its own (default: 1)");
  cmd->add_option("--filter", o->filter, "Only tests whose name or path contains this text");
  cmd->add_option("--junit", o->junit, "Write JUnit XML here, for CI");
  cmd->add_option(
      "--report", o->report,
      "The folder for the reports, one subfolder per test (default: a new one in $TMPDIR)");
  cmd->add_option("--plugin", o->plugins,
                  "A user node plugin (.so) for the robots; repeat for more")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->check(CLI::ExistingFile);
  addFrontEndOptions(*cmd, o->front_end);
  return [o] { return runTests(*o); };
}

}  // namespace canopy::cli
