// The backend's lowering of calls whose arguments are computed (docs/semantics.md, "Split
// equivalence"): the call's status is its body's, whether it runs on the caller's host (the
// arguments are set by a Script when it starts) or on a robot (they travel in the command).

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "canopy/engine/testing/scripted_nodes.h"
#include "differential.h"

namespace canopy::differential {
namespace {

namespace fs = std::filesystem;
namespace format = canopy::format;
namespace engine = canopy::engine;

class Lowering : public ::testing::Test {
 protected:
  void SetUp() override {
    manifest_ = fs::temp_directory_path() /
                ("canopy_lowering_test_nodes_" + std::to_string(::getpid()) + ".json");
    std::ofstream(manifest_) << engine::testing::scriptedNodesManifest();
  }
  void TearDown() override { fs::remove(manifest_); }

  RunResult run(const std::string& source) {
    const std::vector<format::TreeSpec> trees = compileToTrees(source, manifest_.string());
    RunResult r = runHosts(trees, false, 100);
    EXPECT_TRUE(r.finished);
    EXPECT_TRUE(r.diagnostics.empty()) << r.diagnostics.front();
    return r;
  }

  fs::path manifest_;
};

constexpr const char* kPlannerOnly = R"(fleet { planner tpu { tick = 50ms; } }
var v0: int = 1;
var v1: int = 0;
)";

constexpr const char* kOneRobot = R"(fleet {
  planner tpu { tick = 50ms; }
  robot type B { tick = 20ms; }
  robot r1: B;
}
var v0: int = 1;
var v1: int = 0;
)";

TEST_F(Lowering, ASkippedLocalCallWithComputedArgumentsIsSkipped) {
  const RunResult r = run(std::string(kPlannerOnly) + R"(
tree T(a: int, out b: int) { ScriptedAction(script = "K"); }
tree main() { T(a = v0 + 1, b -> v1); }
)");
  EXPECT_EQ(r.root, format::NodeStatus::Skipped) << "the `enter` Script must not make it SUCCESS";
}

TEST_F(Lowering, ASkippedLocalCallWithALocalInitialiserIsSkipped) {
  const RunResult r = run(std::string(kPlannerOnly) + R"(
tree T() {
  var x: int = 2;
  ScriptedAction(script = "K");
}
tree main() { T(); }
)");
  EXPECT_EQ(r.root, format::NodeStatus::Skipped);
}

TEST_F(Lowering, ASkippedRemoteCallWithComputedArgumentsIsSkippedForItsCaller) {
  const RunResult r = run(std::string(kOneRobot) + R"(
tree T(a: int, out b: int) on robot { ScriptedAction(script = "K"); }
tree main() { r1.T(a = v0 + 1, b -> v1); }
)");
  EXPECT_EQ(r.root, format::NodeStatus::Skipped) << "the `command` Script must not make it SUCCESS";
}

TEST_F(Lowering, ComputedArgumentsAreSetOncePerStartNotOnEveryTickOfARunningCall) {
  // A reactive sequence ticks its running child again every tick: the call resumes, and `a`
  // keeps the value it had when the call started, although `b -> v0` changed v0 since.
  const RunResult r = run(std::string(kPlannerOnly) + R"(
tree T(a: int, out b: int) {
  b = a;
  ScriptedAction(script = "RRRS");
  b = a + 10;
}
tree main() {
  reactive sequence { T(a = v0 + 1, b -> v0); }
}
)");
  EXPECT_EQ(r.root, format::NodeStatus::Success);
  EXPECT_EQ(r.variables.at("v0"), 12);
}

TEST_F(Lowering, ACallThatFailedComputesItsArgumentsAgainWhenItIsRetried) {
  // The first attempt fails after writing v0 = 2; the retry starts T again with a = 3.
  const RunResult r = run(std::string(kPlannerOnly) + R"(
tree T(a: int, out b: int) {
  b = a;
  ScriptedAction(script = "RF");
}
tree main() {
  retry(2) { T(a = v0 + 1, b -> v0); }
}
)");
  EXPECT_EQ(r.root, format::NodeStatus::Failure);
  EXPECT_EQ(r.variables.at("v0"), 3);
}

// An array `in` argument is the array's value at the call: copied when the call starts, on the
// caller's host by `enter` as in the command of a split call. The same body runs on the planner
// (`local`) and on r1 (`split`); both must see the copy.
class ArrayInputs : public Lowering, public ::testing::WithParamInterface<bool> {
 protected:
  std::string program(const std::string& tree, const std::string& main) const {
    const bool split = GetParam();
    std::string text = std::string(kOneRobot) + R"(const seven: int[] = [7, 8, 9];
var arr: int[] = [1, 2];
)" + tree;
    // `T(` becomes `r1.T(` and the template a robot tree when split.
    const std::string header = "tree T(";
    const std::size_t open = text.find(header);
    const std::size_t body = text.find('{', open);
    if (split) text.insert(body, "on robot ");
    std::string call = main;
    for (std::size_t at = call.find(" T("); split && at != std::string::npos;
         at = call.find(" T(", at + 4)) {
      call.insert(at + 1, "r1.");
    }
    return text + call;
  }
};

TEST_P(ArrayInputs, ACalleeWritingTheArrayThroughAnOutputStillReadsItsInputAsItWasAtTheCall) {
  const RunResult r = run(program(R"(tree T(a: int[], out b: int[]) {
  b = seven;
  check a[0] == 1 && len(a) == 2;
}
)",
                                  R"(tree main() {
  T(a = arr, b -> arr);
  check arr[2] == 9;
}
)"));
  EXPECT_EQ(r.root, format::NodeStatus::Success) << "`a` must be the copy made when T started";
}

TEST_P(ArrayInputs, AParallelBranchWritingTheCallersArrayIsNotSeenByARunningCall) {
  const RunResult r = run(program(R"(tree T(a: int[]) {
  ScriptedAction(script = "RRRS");
  check a[0] == 1;
}
)",
                                  R"(tree main() {
  parallel all {
    T(a = arr);
    sequence {
      ScriptedAction(script = "RS");
      arr = seven;
    }
  }
  check arr[0] == 7;
}
)"));
  EXPECT_EQ(r.root, format::NodeStatus::Success) << "`a` must not follow the caller's later write";
}

TEST_P(ArrayInputs, AnArrayLocalStartsFromItsInitialValueOnEveryEntry) {
  const RunResult r = run(program(R"(const one: int[] = [5];
tree T() {
  var xs: int[] = [1, 2];
  var ys: int[] = seven;
  check len(xs) == 2 && xs[0] == 1 && len(ys) == 3;
  xs = seven;
  ys = one;
}
)",
                                  R"(tree main() {
  repeat(2) {
    T();
  }
}
)"));
  EXPECT_EQ(r.root, format::NodeStatus::Success)
      << "the second run must not see the first's writes";
}

INSTANTIATE_TEST_SUITE_P(LocalAndSplit, ArrayInputs, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& p) {
                           return p.param ? "split" : "local";
                         });

}  // namespace
}  // namespace canopy::differential
