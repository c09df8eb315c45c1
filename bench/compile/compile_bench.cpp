// Compile-to-bundle benchmark: a fleet of 100 robots whose planner tree has about 10,000
// nodes. Each measurement runs in a fresh process (this program re-executes itself), so
// allocator and cache state do not carry over; the median of the runs is reported.
//
//   compile_bench [RUNS]                      generate, then RUNS compiles and RUNS loads
//   compile_bench --compile FILE DIR          one compile to a bundle: "<ns> <peak RSS KiB>"
//   compile_bench --load DIR HOST             one process: loadBundle, then loadBundle + Tree
//   compile_bench --phases DIR HOST [REPS]    one process: the load's phases, CPU min/median
//   compile_bench --loop DIR HOST REPS        loadBundle + Tree REPS times (for perf record)

#include <fmt/format.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "canopy/compiler/lower/bundle_writer.h"
#include "canopy/engine/remote_channel.h"
#include "canopy/engine/tree.h"
#include "canopy/format/bundle.h"
#include "canopy/format/tree_format.h"
#include "canopy/transport/in_process.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr int kRobots = 100;
constexpr int kTalliesPerRobot = 14;  // 7 planner nodes each: ~10,000 nodes in all

std::string generate() {
  std::string out =
      "import std.nav;\n\nfleet {\n  planner tpu { tick = 100ms; }\n"
      "  robot type Turtle { tick = 50ms; }\n  robot ";
  for (int r = 1; r <= kRobots; ++r) out += fmt::format("{}r{}", r > 1 ? ", " : "", r);
  out +=
      ": Turtle;\n}\n\nvar count: int = 0;\n\n"
      "/// Planner-side bookkeeping between two robot actions.\n"
      "tree Tally(k: int) {\n  sequence {\n    check count >= 0;\n"
      "    count = (count + k) % 1000;\n    fallback {\n      check count < 500;\n"
      "      AlwaysSuccess();\n    }\n  }\n}\n\n"
      "tree main() {\n  parallel all {\n";
  for (int r = 1; r <= kRobots; ++r) {
    out += "    sequence {\n";
    for (int t = 0; t < kTalliesPerRobot; ++t) out += fmt::format("      Tally(k = {});\n", r + t);
    out += fmt::format("      r{}.Spin(angle = 0.5);\n    }}\n", r);
  }
  out += "  }\n}\n";
  return out;
}

long peakRssKiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

int compileOnce(const std::string& file, const std::string& dir) {
  const auto start = Clock::now();
  canopy::Compilation c;
  if (!c.parseFile(file)) return 2;
  c.check();
  const canopy::split::SplitProgram* program = c.split();
  if (!program) return 1;
  canopy::lower::Bundle bundle = canopy::lower::buildBundle(c, *program);
  if (!bundle.problems.empty()) {
    std::fputs(canopy::lower::describeProblems(bundle, c.sources()).c_str(), stderr);
    return 1;
  }
  if (!canopy::lower::writeBundle(bundle, dir).empty()) return 2;
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start);
  std::printf("%lld %ld\n", static_cast<long long>(ns.count()), peakRssKiB());
  return 0;
}

std::int64_t cpuNow() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

/// Channels of every manifest channel on in-process endpoints, for instantiating trees.
struct InProcessChannels {
  explicit InProcessChannels(const canopy::format::BundleManifest& manifest) {
    for (const canopy::format::BundleChannel& ch : manifest.channels) {
      channels.push_back(std::make_unique<canopy::transport::InProcessActionChannel>(ch.name));
      directory.addClient(ch.name, channels.back()->client());
      directory.addServer(ch.name, channels.back()->server());
    }
  }
  std::vector<std::unique_ptr<canopy::transport::InProcessActionChannel>> channels;
  canopy::engine::ChannelDirectory directory;
};

std::string readText(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// One process: the first load, then the medians of 20 warm ones, of loadBundle alone and of
/// loadBundle + instantiating the Tree (its channels connected to in-process endpoints), in
/// wall and thread-CPU time: "<first> <warm> <warm cpu> <tree first> <tree warm> <tree warm cpu>
/// <nodes>" (ns).
int loadOnce(const std::string& dir, const std::string& host) {
  const InProcessChannels in_process(canopy::format::loadManifest(dir));
  std::size_t nodes = 0;
  auto time = [&](bool instantiate) {
    const std::int64_t cpu = cpuNow();
    const auto start = Clock::now();
    canopy::format::LoadedBundle b = canopy::format::loadBundle(dir, host);
    nodes = b.tree.nodes.size();
    if (instantiate) {
      canopy::engine::TreeOptions options;
      options.channels = &in_process.directory;
      canopy::engine::Tree tree(b.tree, options);
      if (tree.size() != nodes) std::abort();
    }
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start);
    return std::pair<long long, long long>{ns.count(), cpuNow() - cpu};
  };
  auto run = [&](bool instantiate) {
    const long long first = time(instantiate).first;
    std::vector<long long> wall, cpu;
    for (int i = 0; i < 20; ++i) {
      const auto [w, c] = time(instantiate);
      wall.push_back(w);
      cpu.push_back(c);
    }
    std::sort(wall.begin(), wall.end());
    std::sort(cpu.begin(), cpu.end());
    return std::array<long long, 3>{first, wall[wall.size() / 2], cpu[cpu.size() / 2]};
  };
  const auto load = run(false);
  const auto tree = run(true);
  std::printf("%lld %lld %lld %lld %lld %lld %zu\n", load[0], load[1], load[2], tree[0], tree[1],
              tree[2], nodes);
  return 0;
}

/// The load's phases one by one, each repeated `reps` times in this process: thread CPU time,
/// minimum and median, and the minor page faults of one warm loadBundle + Tree.
int phases(const std::string& dir, const std::string& host, int reps) {
  namespace format = canopy::format;
  namespace engine = canopy::engine;
  const std::string manifest_text = readText(fs::path(dir) / "manifest.json");
  const format::BundleManifest manifest = format::readManifest(manifest_text);
  const std::string tree_text = readText(fs::path(dir) / ("hosts/" + host + ".tree"));
  const InProcessChannels in_process(manifest);
  engine::TreeOptions options;
  options.channels = &in_process.directory;
  auto measure = [&](const char* what, auto&& f) {
    std::vector<long long> cpu;
    for (int i = 0; i < reps; ++i) {
      const std::int64_t start = cpuNow();
      f();
      cpu.push_back(cpuNow() - start);
    }
    std::sort(cpu.begin(), cpu.end());
    std::printf("%-44s min %6.3f ms  median %6.3f ms\n", what, static_cast<double>(cpu[0]) / 1e6,
                static_cast<double>(cpu[cpu.size() / 2]) / 1e6);
  };
  measure("readManifest (JSON text in memory)", [&] { (void)format::readManifest(manifest_text); });
  measure("sha256Hex of the tree file", [&] { (void)format::sha256Hex(tree_text); });
  measure("readTree (parse + validateTree)", [&] { (void)format::readTree(tree_text); });
  const format::TreeSpec spec = format::readTree(tree_text);
  measure("validateTree alone", [&] { format::validateTree(spec); });
  measure("Tree from the spec read by readTree", [&] { engine::Tree tree(spec, options); });
  format::TreeSpec unsealed = spec;
  unsealed.seal = {};  // as if built by hand: Tree checks it in full
  measure("Tree from the same spec without its seal",
          [&] { engine::Tree tree(unsealed, options); });
  measure("loadBundle", [&] { (void)format::loadBundle(dir, host); });
  measure("loadBundle + Tree", [&] {
    const format::LoadedBundle b = format::loadBundle(dir, host);
    engine::Tree tree(b.tree, options);
  });
  rusage before{}, after{};
  getrusage(RUSAGE_SELF, &before);
  {
    const format::LoadedBundle b = format::loadBundle(dir, host);
    engine::Tree tree(b.tree, options);
  }
  getrusage(RUSAGE_SELF, &after);
  std::printf("minor page faults of one warm loadBundle + Tree: %ld\n",
              after.ru_minflt - before.ru_minflt);
  return 0;
}

int loop(const std::string& dir, const std::string& host, int reps) {
  namespace format = canopy::format;
  namespace engine = canopy::engine;
  const InProcessChannels in_process(format::loadManifest(dir));
  engine::TreeOptions options;
  options.channels = &in_process.directory;
  for (int i = 0; i < reps; ++i) {
    const format::LoadedBundle b = format::loadBundle(dir, host);
    engine::Tree tree(b.tree, options);
  }
  return 0;
}

/// Runs this program with `args` in a fresh process and returns its standard output.
std::string runChild(const std::vector<std::string>& args) {
  int fds[2];
  if (pipe(fds) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(fds[1], 1);
    close(fds[0]);
    close(fds[1]);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv("/proc/self/exe", argv.data());
    _exit(127);
  }
  close(fds[1]);
  std::string out;
  char buffer[256];
  ssize_t n = 0;
  while ((n = read(fds[0], buffer, sizeof buffer)) > 0)
    out.append(buffer, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return out;
}

template <class T>
T median(std::vector<T> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 4 && std::string(argv[1]) == "--compile") return compileOnce(argv[2], argv[3]);
  if (argc == 4 && std::string(argv[1]) == "--load") return loadOnce(argv[2], argv[3]);
  if (argc >= 4 && std::string(argv[1]) == "--phases")
    return phases(argv[2], argv[3], argc > 4 ? std::max(1, std::atoi(argv[4])) : 30);
  if (argc == 5 && std::string(argv[1]) == "--loop")
    return loop(argv[2], argv[3], std::max(1, std::atoi(argv[4])));
  const int runs = argc > 1 ? std::max(5, std::atoi(argv[1])) : 7;
  const fs::path work = fs::temp_directory_path() / "canopy_compile_bench";
  fs::remove_all(work);
  fs::create_directories(work);
  const std::string file = (work / "fleet.task").string();
  const std::string text = generate();
  std::ofstream(file) << text;
  const std::string dir = (work / "bundle").string();
  std::vector<double> ms, rss;
  for (int i = 0; i < runs; ++i) {
    long long ns = 0;
    long kib = 0;
    if (std::sscanf(runChild({argv[0], "--compile", file, dir}).c_str(), "%lld %ld", &ns, &kib) !=
        2) {
      std::fprintf(stderr, "compile failed\n");
      return 1;
    }
    ms.push_back(static_cast<double>(ns) / 1e6);
    rss.push_back(static_cast<double>(kib) / 1024.0);
  }
  std::vector<double> first, warm, warm_cpu, tree_first, tree_warm, tree_warm_cpu;
  std::size_t nodes = 0;
  for (int i = 0; i < runs; ++i) {
    long long v[6] = {};
    if (std::sscanf(runChild({argv[0], "--load", dir, "tpu"}).c_str(),
                    "%lld %lld %lld %lld %lld %lld %zu", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5],
                    &nodes) != 7) {
      std::fprintf(stderr, "load failed\n");
      return 1;
    }
    for (auto [out, k] : {std::pair{&first, 0},
                          {&warm, 1},
                          {&warm_cpu, 2},
                          {&tree_first, 3},
                          {&tree_warm, 4},
                          {&tree_warm_cpu, 5}}) {
      out->push_back(static_cast<double>(v[k]) / 1e6);
    }
  }
  const auto tree_bytes = fs::file_size(work / "bundle/hosts/tpu.tree");
  std::printf("program: %d robots, %zu lines; planner tree: %zu nodes, %ju bytes\n", kRobots,
              static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')), nodes,
              static_cast<uintmax_t>(tree_bytes));
  std::printf("compile to bundle (median of %d fresh processes): %.1f ms, peak RSS %.1f MiB\n",
              runs, median(ms), median(rss));
  std::printf("load planner tree: first in process %.2f ms, warm %.2f ms (CPU %.2f ms)\n",
              median(first), median(warm), median(warm_cpu));
  std::printf("load + instantiate the Tree: first %.2f ms, warm %.2f ms (CPU %.2f ms)\n",
              median(tree_first), median(tree_warm), median(tree_warm_cpu));
  std::printf("(medians of %d processes)\n", runs);
  return 0;
}
