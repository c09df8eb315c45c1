// Engine benchmarks: the shapes BehaviorTree.CPP 4.10.0 was measured on (docs/performance.md
// has the comparison). Run on demand, in Release:
//   canopy_engine_bench --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
// "per_node" counters are seconds per child / node / leaf tick (printed with an n prefix for ns).

#include <benchmark/benchmark.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <new>
#include <string>

#include "canopy/engine/registry.h"
#include "canopy/engine/transition_log.h"
#include "canopy/engine/tree.h"
#include "canopy/format/tree_format.h"

// Counts live heap bytes, to measure what an instantiated tree holds.
namespace {
std::atomic<std::int64_t> g_live_bytes{0};
}  // namespace

void* operator new(std::size_t size) {
  void* p = std::malloc(size + 16);
  if (!p) throw std::bad_alloc();
  *static_cast<std::size_t*>(p) = size;
  g_live_bytes += static_cast<std::int64_t>(size);
  return static_cast<char*>(p) + 16;
}
void* operator new[](std::size_t size) {
  return operator new(size);
}
void* operator new(std::size_t size, std::align_val_t align) {
  // Every alignment the runtime asks for (8) is satisfied by the 16-byte header.
  if (static_cast<std::size_t>(align) > 16) throw std::bad_alloc();
  return operator new(size);
}
void* operator new[](std::size_t size, std::align_val_t align) {
  return operator new(size, align);
}
// g++ cannot see that this free() matches the malloc() in operator new above.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept {
  if (!p) return;
  char* base = static_cast<char*>(p) - 16;
  g_live_bytes -= static_cast<std::int64_t>(*reinterpret_cast<std::size_t*>(base));
  std::free(base);
}
#pragma GCC diagnostic pop
void operator delete[](void* p) noexcept {
  operator delete(p);
}
void operator delete(void* p, std::size_t) noexcept {
  operator delete(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  operator delete(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  operator delete(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  operator delete(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  operator delete(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  operator delete(p);
}

namespace canopy::engine {

using namespace canopy::format;
namespace {

class Succeed final : public SyncActionNode {
 public:
  static PortList providedPorts() { return {}; }
  explicit Succeed(const NodeContext&) {}
  NodeStatus tick() override { return NodeStatus::Success; }
};

class Fail final : public SyncActionNode {
 public:
  static PortList providedPorts() { return {}; }
  explicit Fail(const NodeContext&) {}
  NodeStatus tick() override { return NodeStatus::Failure; }
};

class AlwaysTrue final : public ConditionNode {
 public:
  static PortList providedPorts() { return {}; }
  explicit AlwaysTrue(const NodeContext&) {}
  bool check() override { return true; }
};

/// RUNNING for 100 ticks, then SUCCESS.
class Busy final : public StatefulActionNode {
 public:
  static PortList providedPorts() { return {}; }
  explicit Busy(const NodeContext&) {}
  NodeStatus onStart() override {
    ticks_ = 0;
    return NodeStatus::Running;
  }
  NodeStatus onRunning() override {
    return ++ticks_ >= 100 ? NodeStatus::Success : NodeStatus::Running;
  }
  void onHalted() override {}

 private:
  int ticks_ = 0;
};

/// y = x + 1 through typed ports.
class CopyPlusOne final : public SyncActionNode {
 public:
  static PortList providedPorts() {
    return {inputPort<double>("x", "input"), outputPort<double>("y", "output")};
  }
  explicit CopyPlusOne(const NodeContext& ctx)
      : x_(ctx.input<double>("x")), y_(ctx.output<double>("y")) {}
  NodeStatus tick() override {
    y_.set(x_.get() + 1.0);
    return NodeStatus::Success;
  }

 private:
  InputPort<double> x_;
  OutputPort<double> y_;
};

const NodeRegistry& registry() {
  static NodeRegistry* r = [] {
    auto* reg = new NodeRegistry;
    reg->add<Succeed>("Succeed", Placement::Any);
    reg->add<Fail>("Fail", Placement::Any);
    reg->add<AlwaysTrue>("AlwaysTrue", Placement::Any);
    reg->add<Busy>("Busy", Placement::Any);
    reg->add<CopyPlusOne>("CopyPlusOne", Placement::Any);
    return reg;
  }();
  return *r;
}

std::unique_ptr<Tree> instantiate(const TreeSpec& spec) {
  TreeOptions options;
  options.registry = &registry();
  return std::make_unique<Tree>(spec, options);
}

/// prefix + number; spelled out because g++ 12 -O3 warns falsely on `"a" + std::to_string(i)`.
std::string indexed(std::string_view prefix, int i) {
  std::string s(prefix);
  s += std::to_string(i);
  return s;
}

void perNode(benchmark::State& state, double nodes) {
  state.counters["per_node"] = benchmark::Counter(
      nodes, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void tickLoop(benchmark::State& state, Tree& tree) {
  for (auto _ : state) benchmark::DoNotOptimize(tree.tickOnce());
}

void bmSequenceOf1000SyncActions(benchmark::State& state) {
  TreeBuilder b;
  b.sequence("root");
  for (int i = 0; i < 1000; ++i) b.user(indexed("a", i), "Succeed");
  auto tree = instantiate(b.build());
  tickLoop(state, *tree);
  perNode(state, 1000);
}
BENCHMARK(bmSequenceOf1000SyncActions);

void bmSequenceOf1000AlwaysSuccess(benchmark::State& state) {
  TreeBuilder b;
  b.sequence("root");
  for (int i = 0; i < 1000; ++i) b.alwaysSuccess(indexed("a", i));
  auto tree = instantiate(b.build());
  tickLoop(state, *tree);
  perNode(state, 1000);
}
BENCHMARK(bmSequenceOf1000AlwaysSuccess);

void bmSequenceOf1000WithTransitionLog(benchmark::State& state) {
  TreeBuilder b;
  b.sequence("root");
  for (int i = 0; i < 1000; ++i) b.user(indexed("a", i), "Succeed");
  auto tree = instantiate(b.build());
  const std::string path =
      (std::filesystem::temp_directory_path() / "canopy_bench_log.cnpytrc").string();
  {
    TransitionLog log(path, *tree, 1 << 16);
    tree->setTransitionLog(&log);
    tickLoop(state, *tree);
    tree->setTransitionLog(nullptr);
  }
  std::filesystem::remove(path);
  perNode(state, 1000);
}
BENCHMARK(bmSequenceOf1000WithTransitionLog);

void bmNestedSequences(benchmark::State& state) {
  const auto depth = static_cast<int>(state.range(0));
  TreeBuilder b;
  for (int i = 0; i < depth; ++i) b.sequence(indexed("s", i));
  b.user("leaf", "Succeed");
  auto tree = instantiate(b.build());
  tickLoop(state, *tree);
  perNode(state, depth + 1);
}
BENCHMARK(bmNestedSequences)->Arg(100)->Arg(10);

void bmFallbackOf999FailingAnd1Succeeding(benchmark::State& state) {
  TreeBuilder b;
  b.fallback("root");
  for (int i = 0; i < 999; ++i) b.user(indexed("f", i), "Fail");
  b.user("ok", "Succeed");
  auto tree = instantiate(b.build());
  tickLoop(state, *tree);
  perNode(state, 1000);
}
BENCHMARK(bmFallbackOf999FailingAnd1Succeeding);

void bmReactiveSequenceConditionAndBusyAction(benchmark::State& state) {
  TreeBuilder b;
  b.reactiveSequence("root").user("cond", "AlwaysTrue").user("act", "Busy").end();
  auto tree = instantiate(b.build());
  tickLoop(state, *tree);
  state.counters["per_root_tick"] = benchmark::Counter(
      1, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(bmReactiveSequenceConditionAndBusyAction);

TreeSpec blackboardLeaves(bool script) {
  TreeBuilder b;
  b.slot("x", 1.0);
  for (int i = 0; i < 1000; ++i) b.slot(indexed("y", i), 0.0);
  b.sequence("root");
  for (int i = 0; i < 1000; ++i) {
    const std::string y = indexed("y", i);
    if (script) {
      b.script(indexed("s", i), std::string("load x; push.f 1.0; add.f; store ").append(y));
    } else {
      b.user(indexed("c", i), "CopyPlusOne", {{"x", "$x"}, {"y", std::string("$").append(y)}});
    }
  }
  return b.build();
}

void bm1000LeavesReadXWriteY(benchmark::State& state) {
  auto tree = instantiate(blackboardLeaves(false));
  tickLoop(state, *tree);
  perNode(state, 1000);
}
BENCHMARK(bm1000LeavesReadXWriteY);

void bm1000ScriptsReadXWriteY(benchmark::State& state) {
  auto tree = instantiate(blackboardLeaves(true));
  tickLoop(state, *tree);
  perNode(state, 1000);
}
BENCHMARK(bm1000ScriptsReadXWriteY);

/// 10,001 nodes: a root Sequence of 100 Sequences, each with 33 user actions reading a slot,
/// 33 expression conditions and 33 AlwaysSuccess leaves.
std::string tenThousandNodeTree() {
  TreeBuilder b("big");
  b.slot("x", 1.0).slot("y", 0.0);
  b.sequence("root");
  for (int g = 0; g < 100; ++g) {
    b.sequence(indexed("g", g));
    for (int i = 0; i < 33; ++i) {
      b.user(indexed("u", i), "CopyPlusOne", {{"x", "$x"}, {"y", "$y"}});
      b.condition(indexed("c", i), "load x; push.f 0.5; gt.f");
      b.alwaysSuccess(indexed("s", i));
    }
    b.end();
  }
  b.end();
  return writeTree(b.build());
}

void bmLoad10000NodeTree(benchmark::State& state) {
  const std::string text = tenThousandNodeTree();
  std::int64_t bytes = 0;
  std::size_t nodes = 0;
  for (auto _ : state) {
    const std::int64_t before = g_live_bytes;
    auto tree = instantiate(readTree(text));
    bytes = g_live_bytes - before;
    nodes = tree->size();
    benchmark::DoNotOptimize(tree);
  }
  state.counters["nodes"] = static_cast<double>(nodes);
  state.counters["bytes_per_node"] = static_cast<double>(bytes) / static_cast<double>(nodes);
  state.counters["text_bytes"] = static_cast<double>(text.size());
}
BENCHMARK(bmLoad10000NodeTree)->Unit(benchmark::kMillisecond);

/// The same shape with built-in leaves only (no ports, no expressions).
void bmLoad10000BuiltinNodeTree(benchmark::State& state) {
  TreeBuilder b("plain");
  b.sequence("root");
  for (int g = 0; g < 100; ++g) {
    b.fallback(indexed("g", g));
    for (int i = 0; i < 99; ++i) b.alwaysFailure(indexed("f", i));
    b.end();
  }
  b.end();
  const std::string text = writeTree(b.build());
  for (auto _ : state) benchmark::DoNotOptimize(instantiate(readTree(text)));
}
BENCHMARK(bmLoad10000BuiltinNodeTree)->Unit(benchmark::kMillisecond);

void bmParse10000NodeTreeOnly(benchmark::State& state) {
  const std::string text = tenThousandNodeTree();
  for (auto _ : state) benchmark::DoNotOptimize(readTree(text));
}
BENCHMARK(bmParse10000NodeTreeOnly)->Unit(benchmark::kMillisecond);

void bmValidate10000NodeTreeOnly(benchmark::State& state) {
  const TreeSpec spec = readTree(tenThousandNodeTree());
  for (auto _ : state) validateTree(spec);
}
BENCHMARK(bmValidate10000NodeTreeOnly)->Unit(benchmark::kMillisecond);

void bmInstantiate10000NodeTreeOnly(benchmark::State& state) {
  const TreeSpec spec = readTree(tenThousandNodeTree());
  for (auto _ : state) benchmark::DoNotOptimize(instantiate(spec));
}
BENCHMARK(bmInstantiate10000NodeTreeOnly)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace canopy::engine

int main(int argc, char** argv) {
  // The first load in the process (cold caches, first page faults), reported once.
  {
    const std::string text = canopy::engine::tenThousandNodeTree();
    const auto begin = std::chrono::steady_clock::now();
    auto tree = canopy::engine::instantiate(canopy::format::readTree(text));
    const auto took = std::chrono::steady_clock::now() - begin;
    std::printf("first 10,000-node load in process: %.3f ms (%u nodes)\n",
                std::chrono::duration<double, std::milli>(took).count(), tree->size());
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
