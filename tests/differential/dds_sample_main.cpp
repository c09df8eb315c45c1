// canopy_differential_dds: the differential check over real DDS between processes. Each
// generated case is compiled to a bundle and run as `canopy agent` processes on loopback (one
// per robot that serves a channel, then the planner), each writing its transition log with
// --log; the node events read back from the logs must be split-equivalent (docs/semantics.md)
// to those of the unsplit program run in one engine with a transition log of its own.
//
// The hosts' logs are merged in causal order (engine::TraceSet): each host's events in its own
// order, and a tick that took in a goal or a reply after the other host's tick that sent it
// (the logs record every command and reply with its goal id), by time otherwise. Time alone
// does not give that order: a tick samples the clock once, when it first needs it, which may
// be after it sent a goal or before it took in a reply another host sent later.
//
// Agents tick on wake-ups as well as at their period, so the programs here have no time-based
// nodes (GeneratorOptions::time_nodes): with tick-counted leaves only, an extra tick is an
// extra RUNNING tick, which the equivalence already allows.
//
//   canopy_differential_dds --canopy BIN --plugin LIB.so --domain 160 --first 1 --count 10
//   --keep DIR   keep each case's bundle, logs and agent output under DIR
//   --robots-per-process shared   every robot in one process (`canopy agent --hosts`)

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "canopy/engine/testing/scripted_nodes.h"
#include "differential.h"
#include "program_generator.h"

namespace fs = std::filesystem;
namespace format = canopy::format;
namespace engine = canopy::engine;
using namespace canopy::differential;
using Clock = std::chrono::steady_clock;

namespace {

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// An agent process whose stdout and stderr go to files.
class Agent {
 public:
  Agent(const std::string& program, std::vector<std::string> args, const fs::path& out,
        const fs::path& err)
      : out_(out), err_(err) {
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      const int o = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (o < 0 || e < 0) _exit(126);
      dup2(o, STDOUT_FILENO);
      dup2(e, STDERR_FILENO);
      std::vector<char*> argv{const_cast<char*>(program.c_str())};
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(program.c_str(), argv.data());
      _exit(127);
    }
  }
  ~Agent() {
    if (!done_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  Agent(const Agent&) = delete;
  Agent& operator=(const Agent&) = delete;

  /// Waits until stdout contains `line`; false on timeout or exit.
  bool waitForOutput(const std::string& line, std::chrono::seconds timeout) {
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      if (readAll(out_).find(line) != std::string::npos) return true;
      if (exited()) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
  /// Waits for the process to exit; its exit status, or -1 on timeout / a signal.
  int wait(std::chrono::seconds timeout) {
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      if (exited()) return status_;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return -1;
  }
  void signal(int sig) const {
    if (!done_) kill(pid_, sig);
  }
  std::string diagnostics() const { return readAll(err_); }

 private:
  bool exited() {
    if (done_) return true;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) != pid_) return false;
    done_ = true;
    status_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return true;
  }
  pid_t pid_ = -1;
  fs::path out_, err_;
  bool done_ = false;
  int status_ = -1;
};

std::string numbered(const std::vector<std::string>& lines, std::size_t mark) {
  std::string out;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    out += fmt::format("  {}{:>4} {}\n", i == mark ? ">>" : "  ", i, lines[i]);
  }
  return out;
}

struct Settings {
  std::string canopy, plugin, keep;
  int domain = 160;
  bool shared = false;  ///< Every robot in one agent process.
};

/// Runs one case; empty when equivalent, "skip" when the unsplit run is not usable here,
/// otherwise the report.
std::string runCase(const GeneratedProgram& program, const Settings& settings,
                    const fs::path& manifest, const fs::path& dir, MergeOrder& order) {
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::vector<format::TreeSpec> unsplit = compileToTrees(program.unsplit_source, manifest);
  const std::string ref_log = (dir / "unsplit.log").string();
  const format::NodeStatus want = runLogged(unsplit.at(0), ref_log, 5000);
  // The planner agent exits on SUCCESS or FAILURE only.
  if (want != format::NodeStatus::Success && want != format::NodeStatus::Failure) return "skip";
  const std::vector<std::string> want_events =
      canonical(eventsFromLogs({ref_log}, unsplit), program.labels);

  const std::string bundle = (dir / "bundle").string();
  const std::vector<format::TreeSpec> trees =
      writeSplitBundle(program.split_source, manifest.string(), bundle);
  const std::string epoch = std::to_string(
      std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
          .count());
  auto args = [&](const std::string& option, const std::string& hosts) {
    return std::vector<std::string>{"agent",    bundle,
                                    option,     hosts,
                                    "--domain", std::to_string(settings.domain),
                                    "--plugin", settings.plugin,
                                    "--log",    (dir / "{host}.log").string(),
                                    "--epoch",  epoch};
  };
  // The robots: one process each, or (--robots-per-process shared) all in one.
  std::vector<std::string> groups;
  for (std::size_t t = 1; t < trees.size(); ++t) {
    if (settings.shared && !groups.empty()) {
      groups.back() += "," + trees[t].host;
    } else {
      groups.push_back(trees[t].host);
    }
  }
  std::vector<std::unique_ptr<Agent>> robots;
  std::vector<std::string> logs{(dir / (trees[0].host + ".log")).string()};
  for (std::size_t t = 1; t < trees.size(); ++t)
    logs.push_back((dir / (trees[t].host + ".log")).string());
  std::string report;
  for (const std::string& group : groups) {
    const std::string stem = settings.shared ? "robots" : group;
    robots.push_back(std::make_unique<Agent>(settings.canopy, args("--hosts", group),
                                             dir / (stem + ".out"), dir / (stem + ".err")));
  }
  for (std::size_t r = 0; r < robots.size(); ++r) {
    const std::string ready = groups[r].find(',') == std::string::npos
                                  ? "canopy-agent: ready host=" + groups[r]
                                  : "canopy-agent: ready hosts=" + groups[r];
    if (!robots[r]->waitForOutput(ready, std::chrono::seconds(30))) {
      return fmt::format("robot agent {} did not get ready:\n{}", groups[r],
                         robots[r]->diagnostics());
    }
  }
  Agent planner(settings.canopy, args("--host", trees[0].host), dir / (trees[0].host + ".out"),
                dir / (trees[0].host + ".err"));
  const int exit = planner.wait(std::chrono::seconds(60));
  for (auto& r : robots) r->signal(SIGINT);
  for (auto& r : robots) {
    if (r->wait(std::chrono::seconds(15)) != 0) report += "a robot agent did not stop cleanly\n";
  }
  if (exit != 0 && exit != 1) {
    return fmt::format("the planner agent ended with {} (-1: timeout or signal):\n{}", exit,
                       planner.diagnostics());
  }
  const format::NodeStatus got =
      exit == 0 ? format::NodeStatus::Success : format::NodeStatus::Failure;
  const std::vector<std::string> got_events =
      canonical(eventsFromLogs(logs, trees, &order), program.labels);
  if (got != want) {
    report += fmt::format("root status {} over DDS, {} unsplit\n", format::toString(got),
                          format::toString(want));
  }
  if (got_events != want_events) {
    std::size_t mark = 0;
    while (mark < want_events.size() && mark < got_events.size() &&
           want_events[mark] == got_events[mark]) {
      ++mark;
    }
    report += fmt::format(
        "the event sequences differ at event {}\n--- unsplit (canonical)\n{}--- over DDS "
        "(canonical)\n{}",
        mark, numbered(want_events, mark), numbered(got_events, mark));
  }
  if (!report.empty()) {
    report += "--- planner diagnostics\n" + planner.diagnostics();
    for (std::size_t r = 0; r < robots.size(); ++r) {
      report += "--- " + trees[r + 1].host + " diagnostics\n" + robots[r]->diagnostics();
    }
  }
  return report;
}

}  // namespace

int main(int argc, char** argv) {
  Settings settings;
  std::uint64_t first = 1, count = 10;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string arg = argv[i], value = argv[i + 1];
    if (arg == "--canopy") {
      settings.canopy = value;
    } else if (arg == "--plugin") {
      settings.plugin = value;
    } else if (arg == "--domain") {
      settings.domain = std::stoi(value);
    } else if (arg == "--first") {
      first = std::stoull(value);
    } else if (arg == "--count") {
      count = std::stoull(value);
    } else if (arg == "--keep") {
      settings.keep = value;
    } else if (arg == "--robots-per-process" && (value == "one" || value == "shared")) {
      settings.shared = value == "shared";
    } else {
      std::cerr << "unknown option " << arg << "\n";
      return 2;
    }
  }
  if (settings.canopy.empty() || settings.plugin.empty() || (argc % 2) == 0) {
    std::cerr << "usage: canopy_differential_dds --canopy BIN --plugin LIB.so [--domain N] "
                 "[--first S] [--count C] [--keep DIR] [--robots-per-process one|shared]\n";
    return 2;
  }
  const fs::path root =
      settings.keep.empty()
          ? fs::temp_directory_path() / fmt::format("canopy_differential_dds_{}", ::getpid())
          : fs::path(settings.keep);
  fs::create_directories(root);
  const fs::path manifest = root / "scripted_nodes.json";
  std::ofstream(manifest) << engine::testing::scriptedNodesManifest();

  GeneratorOptions options;
  options.time_nodes = false;
  options.max_nodes = 16;
  std::uint64_t ran = 0, failures = 0, skipped = 0;
  MergeOrder order;
  const auto start = Clock::now();
  fmt::print(
      "canopy_differential_dds: events of several hosts are merged in causal order (each "
      "command and reply taken in after its send; by time otherwise)\n");
  // `count` cases that the planner agent can finish; seeds whose unsplit run does not end in
  // SUCCESS or FAILURE are passed over (at most three times as many seeds are tried).
  for (std::uint64_t seed = first; ran < count && seed < first + 3 * count; ++seed) {
    const GeneratedProgram program = generateProgram(seed, options);
    std::string report;
    try {
      report = runCase(program, settings, manifest, root / fmt::format("seed{}", seed), order);
    } catch (const std::exception& e) {
      report = e.what();
    }
    if (report == "skip") {
      ++skipped;
      continue;
    }
    ++ran;
    if (!report.empty()) {
      ++failures;
      fmt::print(
          "seed {}: {}\nrerun: canopy_differential_dds ... --first {} --count 1 --keep "
          "DIR\n--- split program\n{}\n",
          seed, report, seed, program.split_source);
    }
  }
  if (settings.keep.empty()) fs::remove_all(root);
  fmt::print(
      "canopy_differential_dds: {} cases over DDS (domain {}), {} differ, {} seeds "
      "passed over, {:.1f} s; {} goals and replies taken in after their send, {} of them "
      "stamped earlier than it\n",
      ran, settings.domain, failures, skipped,
      std::chrono::duration<double>(Clock::now() - start).count(), order.matched,
      order.stamped_before_send);
  return failures == 0 && ran == count ? 0 : 1;
}
