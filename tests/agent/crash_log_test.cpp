// A SIGKILLed agent's transition log (labels dds and agents; DDS domain 150, one partition per
// run). The planner of programs/ticker.task prints `note tick` on stdout (flushed) just before
// its Note node's IDLE -> SUCCESS is logged, so the lines read from the pipe after the kill
// count the cycles the agent really ran, however loaded the machine: the log must hold all of
// them but at most the one being logged when the kill came.

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "agent_process.h"
#include "canopy/engine/transition_log.h"

namespace {

using canopy::agent::testing::ChildProcess;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

const std::string kCanopy = CANOPY_BIN;
const std::string kAgent = CANOPY_AGENT_BIN;
const std::string kPlugin = CANOPY_WORK_NODES;
const fs::path kPrograms = CANOPY_AGENT_PROGRAMS;
constexpr int kDomain = 150;
constexpr int kRuns = 50;
constexpr std::uint32_t kSeed = 20261221;

void run(std::vector<std::string> args) {
  ChildProcess p(kCanopy, std::move(args));
  ASSERT_EQ(p.wait(60s), 0) << p.errText();
}

/// The Note node's IDLE -> SUCCESS records: one per cycle that reached the log.
int loggedTicks(const canopy::engine::TraceSet& trace) {
  int n = 0;
  for (const canopy::engine::TraceRecord& r : trace.records()) {
    const std::string path = trace.path(r);
    n += path.find("Note") != std::string::npos && r.from == canopy::engine::NodeStatus::Idle &&
         r.to == canopy::engine::NodeStatus::Success;
  }
  return n;
}

TEST(CrashLog, AKilledAgentsLogHoldsEveryTickButTheOneBeingLogged) {
  const fs::path scratch = fs::temp_directory_path() / ("canopy-crash-" + std::to_string(getpid()));
  fs::create_directories(scratch);
  run({"nodes", kPlugin, "-o", (scratch / "nodes.json").string()});
  const fs::path bundle = scratch / "ticker";
  run({"compile", (kPrograms / "ticker.task").string(), "-o", bundle.string(), "--nodes",
       (scratch / "nodes.json").string()});

  std::cout << "seed " << kSeed << "\n";
  std::mt19937 random(kSeed);
  std::uniform_int_distribution<int> after_ms(50, 500);
  int torn = 0;
  for (int i = 0; i < kRuns; ++i) {
    const fs::path log = scratch / fmt::format("tpu.{}.trace", i);
    ChildProcess agent(kAgent, {bundle.string(), "--host", "tpu", "--domain",
                                std::to_string(kDomain), "--partition", fmt::format("crash{}", i),
                                "--plugin", kPlugin, "--log", log.string()});
    ASSERT_TRUE(agent.waitForLine("note tick", 20s)) << agent.errText();
    const int wait_ms = after_ms(random);
    std::this_thread::sleep_for(std::chrono::milliseconds(wait_ms));
    agent.killHard();
    agent.waitForLine("(the pipe's end)", 5s);  // reads stdout to its end
    const int printed = agent.count("note tick");

    canopy::engine::TraceSet trace;
    ASSERT_NO_THROW(trace = canopy::engine::TraceSet::load({log.string()}))
        << "run " << i << " (killed after " << wait_ms << " ms)";
    const int logged = loggedTicks(trace);
    EXPECT_LE(logged, printed) << "run " << i;
    EXPECT_GE(logged, printed - 1)
        << "run " << i << " (killed after " << wait_ms << " ms): the log lost ticks";
    // A kill inside a write may leave the last record torn: said, never an error.
    for (const std::string& w : trace.warnings()) {
      EXPECT_NE(w.find("is torn ("), std::string::npos) << w;
      ++torn;
    }
  }
  std::cout << kRuns << " kills, " << torn << " torn last records\n";
  fs::remove_all(scratch);
}

}  // namespace
