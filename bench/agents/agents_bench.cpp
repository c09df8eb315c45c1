// agents_bench: whole `canopy agent` processes on this machine (docs/performance.md, "Agents").
//
//   agents_bench [--window SECONDS] [--discovery-server] [N...]      default: 1 3 10 30
//
// --discovery-server starts Fast DDS's discovery server (fast-discovery-server, fastdds-tools) on
// loopback and points every agent at it instead of multicast discovery.
//
// 1. Start to first command: a planner of a one-robot fleet runs; a robot agent is started
//    (fork + exec) and the time to its first "work start" line is taken, 7 times (the robot is
//    killed after each, and the next one started once the planner has noticed).
// 2. Robots one planner drives: N robot agents and a planner with a 50 ms tick that keeps every
//    robot busy with 500 ms jobs, one after another. Over the window it reports the planner's
//    reaction gap (a robot's "work done" to its next "work start": status -> planner tick ->
//    command -> robot tick), the jobs done against the ideal, and the CPU the planner and the
//    whole fleet used. The planner holds its period while the gap stays within one period.

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

const std::string kCanopy = CANOPY_BIN;
const std::string kPlugin = CANOPY_WORK_NODES;

struct Line {
  Clock::time_point at;
  std::string text;
};

/// One child with its stdout read into timestamped lines; stderr goes to a file.
struct Child {
  pid_t pid = -1;
  int fd = -1;
  std::string partial;
  std::vector<Line> lines;
  Clock::time_point started;

  Child(std::vector<std::string> args, const fs::path& err, const std::string& program = kCanopy) {
    int out[2];
    if (pipe(out) != 0) throw std::runtime_error("pipe");
    started = Clock::now();
    pid = fork();
    if (pid == 0) {
      dup2(out[1], STDOUT_FILENO);
      const int e = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(e, STDERR_FILENO);
      close(out[0]);
      close(out[1]);
      std::vector<char*> argv{const_cast<char*>(program.c_str())};
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(program.c_str(), argv.data());
      _exit(127);
    }
    close(out[1]);
    fd = out[0];
    fcntl(fd, F_SETFL, O_NONBLOCK);
  }
  ~Child() {
    if (pid > 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
    close(fd);
  }
  void read() {
    char chunk[4096];
    for (ssize_t n; (n = ::read(fd, chunk, sizeof chunk)) > 0;) {
      partial.append(chunk, static_cast<std::size_t>(n));
      for (auto p = partial.find('\n'); p != std::string::npos; p = partial.find('\n')) {
        lines.push_back({Clock::now(), partial.substr(0, p)});
        partial.erase(0, p + 1);
      }
    }
  }
  bool has(const std::string& text) const {
    return std::any_of(lines.begin(), lines.end(), [&](const Line& l) { return l.text == text; });
  }
  void stop() {
    kill(pid, SIGTERM);
    waitpid(pid, nullptr, 0);
    pid = -1;
  }
};

/// Reads every child until `done()` or `timeout`; false on timeout.
template <class Done>
bool pump(std::vector<Child*> children, Done done, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!done()) {
    if (Clock::now() >= deadline) return false;
    std::vector<pollfd> fds;
    for (auto* c : children) fds.push_back({c->fd, POLLIN, 0});
    ::poll(fds.data(), fds.size(), 20);
    for (auto* c : children) c->read();
  }
  return true;
}

/// utime + stime of a process, in seconds.
double cpuSeconds(pid_t pid) {
  std::ifstream in(fmt::format("/proc/{}/stat", pid));
  std::string text((std::istreambuf_iterator<char>(in)), {});
  const auto close = text.rfind(')');
  std::istringstream fields(text.substr(close + 2));
  std::string skip;
  for (int i = 0; i < 11; ++i) fields >> skip;  // fields 3..13
  double utime = 0, stime = 0;
  fields >> utime >> stime;
  return (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

double ms(Clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

void run(std::vector<std::string> args) {
  Child c(std::move(args), "/dev/null");
  int status = 0;
  waitpid(c.pid, &status, 0);
  c.pid = -1;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) throw std::runtime_error("canopy failed");
}

fs::path compileFleet(const fs::path& dir, int robots) {
  std::string names, jobs;
  for (int i = 1; i <= robots; ++i) {
    names += fmt::format("{}r{}", i > 1 ? ", " : "", i);
    jobs += fmt::format("    Jobs(r = r{0}, label = \"r{0}\", lost = \"lost r{0}\");\n", i);
  }
  const std::string program = fmt::format(
      "fleet {{\n  planner tpu {{ tick = 50ms; }}\n  robot type Worker {{ tick = 50ms; }}\n"
      "  robot {}: Worker;\n}}\n\n"
      "tree Jobs(r: Worker, label: string, lost: string) {{\n  repeat {{\n    fallback {{\n"
      "      r.Work(label = label, duration = 500ms);\n      Note(text = lost);\n    }}\n  "
      "}}\n}}\n\n"
      "tree main() {{\n  parallel all {{\n{}  }}\n}}\n",
      names, robots > 1 ? jobs : jobs + "    AlwaysSuccess();\n");
  const fs::path source = dir / fmt::format("fleet{}.task", robots);
  std::ofstream(source) << program;
  const fs::path bundle = dir / fmt::format("fleet{}", robots);
  run({"compile", source.string(), "-o", bundle.string(), "--nodes",
       (dir / "nodes.json").string()});
  return bundle;
}

/// Set when a run fails: the agents' stderr files are kept in the scratch folder.
bool keep_logs = false;

/// "ip:port" of the discovery server every agent uses; empty: multicast discovery.
std::string discovery_server;

std::vector<std::string> agentArgs(const fs::path& bundle, const std::string& host, int domain,
                                   const std::string& lease) {
  std::vector<std::string> args = {
      "agent",    bundle.string(), "--host",  host,  "--domain", std::to_string(domain),
      "--plugin", kPlugin,         "--lease", lease, "--quiet"};
  if (!discovery_server.empty()) {
    args.push_back("--discovery-server");
    args.push_back(discovery_server);
  }
  return args;
}

void startToFirstCommand(const fs::path& dir) {
  const fs::path bundle = compileFleet(dir, 1);
  Child planner(agentArgs(bundle, "tpu", 158, "1s"), dir / "tpu-first.err");
  std::vector<double> times;
  for (int i = 0; i < 7; ++i) {
    Child robot(agentArgs(bundle, "r1", 158, "1s"), dir / "r1-first.err");
    const bool got = pump(
        {&robot, &planner}, [&] { return robot.has("work start r1"); }, 30s);
    if (!got) {
      fmt::print("  run {}: no command within 30 s\n", i);
      continue;
    }
    for (const auto& l : robot.lines) {
      if (l.text == "work start r1") times.push_back(ms(l.at - robot.started));
    }
    const std::size_t lost = static_cast<std::size_t>(
        std::count_if(planner.lines.begin(), planner.lines.end(),
                      [](const Line& l) { return l.text == "note lost r1"; }));
    kill(robot.pid, SIGKILL);
    waitpid(robot.pid, nullptr, 0);
    robot.pid = -1;
    pump(
        {&planner},
        [&] {
          return static_cast<std::size_t>(
                     std::count_if(planner.lines.begin(), planner.lines.end(),
                                   [](const Line& l) { return l.text == "note lost r1"; })) > lost;
        },
        10s);
  }
  fmt::print(
      "start to first command (fork+exec of `canopy agent` to the robot's first goal), "
      "{} runs: median {:.0f} ms, min {:.0f} ms, max {:.0f} ms\n",
      times.size(), percentile(times, 0.5),
      times.empty() ? 0 : *std::min_element(times.begin(), times.end()),
      times.empty() ? 0 : *std::max_element(times.begin(), times.end()));
}

void drive(const fs::path& dir, int robots, std::chrono::seconds window) {
  const fs::path bundle = compileFleet(dir, robots);
  const int domain = 159;
  std::vector<std::unique_ptr<Child>> fleet;
  for (int i = 1; i <= robots; ++i) {
    fleet.push_back(std::make_unique<Child>(agentArgs(bundle, fmt::format("r{}", i), domain, "2s"),
                                            dir / fmt::format("r{}.err", i)));
  }
  std::vector<Child*> all;
  for (auto& c : fleet) all.push_back(c.get());
  const auto up = Clock::now();
  if (!pump(
          all,
          [&] {
            return std::all_of(all.begin(), all.end(), [](Child* c) { return !c->lines.empty(); });
          },
          120s)) {
    fmt::print("N={}: robots not ready within 120 s (agents' stderr in {})\n", robots,
               dir.string());
    keep_logs = true;
    return;
  }
  const double ready_s = ms(Clock::now() - up) / 1000;
  Child planner(agentArgs(bundle, "tpu", domain, "2s"), dir / "tpu.err");
  all.push_back(&planner);
  // Warm-up: every robot has finished a job.
  const bool warm = pump(
      all,
      [&] {
        for (int i = 0; i < robots; ++i) {
          if (!fleet[static_cast<std::size_t>(i)]->has(fmt::format("work done r{}", i + 1)))
            return false;
        }
        return true;
      },
      120s);
  if (!warm) {
    int idle = 0;
    for (int i = 0; i < robots; ++i) {
      if (!fleet[static_cast<std::size_t>(i)]->has(fmt::format("work done r{}", i + 1))) ++idle;
    }
    fmt::print("N={}: {} robots finished no job within 120 s (agents' stderr in {})\n", robots,
               idle, dir.string());
    keep_logs = true;
    return;
  }
  double fleet_cpu0 = 0;
  for (auto* c : all) fleet_cpu0 += cpuSeconds(c->pid);
  const double planner_cpu0 = cpuSeconds(planner.pid);
  const auto start = Clock::now();
  pump(
      all, [] { return false; }, window);
  const auto end = Clock::now();
  double fleet_cpu = -fleet_cpu0;
  for (auto* c : all) fleet_cpu += cpuSeconds(c->pid);
  const double planner_cpu = cpuSeconds(planner.pid) - planner_cpu0;
  std::vector<double> gaps;
  int jobs = 0;
  for (int i = 0; i < robots; ++i) {
    const auto& lines = fleet[static_cast<std::size_t>(i)]->lines;
    const std::string done = fmt::format("work done r{}", i + 1);
    const std::string next = fmt::format("work start r{}", i + 1);
    for (std::size_t k = 0; k < lines.size(); ++k) {
      if (lines[k].text != done || lines[k].at < start || lines[k].at > end) continue;
      ++jobs;
      for (std::size_t j = k + 1; j < lines.size(); ++j) {
        if (lines[j].text == next) {
          gaps.push_back(ms(lines[j].at - lines[k].at));
          break;
        }
      }
    }
  }
  const double seconds = ms(end - start) / 1000;
  const double ideal = robots * seconds / 0.5;
  fmt::print(
      "N={:3}: robots up in {:.1f} s; over {:.0f} s: {} jobs ({:.0f}% of back-to-back), reaction "
      "gap median {:.0f} ms p95 {:.0f} ms max {:.0f} ms; planner CPU {:.1f}% of a core, fleet "
      "{:.1f}% of the 2 cores\n",
      robots, ready_s, seconds, jobs, 100.0 * jobs / ideal, percentile(gaps, 0.5),
      percentile(gaps, 0.95), gaps.empty() ? 0 : *std::max_element(gaps.begin(), gaps.end()),
      100 * planner_cpu / seconds, 100 * fleet_cpu / seconds / 2);
  planner.stop();
  for (auto& c : fleet) c->stop();
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> counts;
  std::chrono::seconds window{10};
  bool with_server = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--window" && i + 1 < argc) {
      window = std::chrono::seconds(std::stoi(argv[++i]));
    } else if (a == "--discovery-server") {
      with_server = true;
    } else {
      counts.push_back(std::stoi(a));
    }
  }
  if (counts.empty()) counts = {1, 3, 10, 30};
  const fs::path dir = fs::temp_directory_path() / fmt::format("canopy-agents-bench-{}", getpid());
  fs::create_directories(dir);
  std::unique_ptr<Child> server;
  if (with_server) {
    // Fast DDS's discovery server (fastdds-tools), id 0, on loopback; the binary itself, not the
    // `fastdds discovery` wrapper, whose child would outlive the wrapper's SIGKILL.
    const std::string port = std::to_string(20000 + getpid() % 20000);
    discovery_server = "127.0.0.1:" + port;
    server =
        std::make_unique<Child>(std::vector<std::string>{"-i", "0", "-l", "127.0.0.1", "-p", port},
                                dir / "discovery-server.log", "/usr/bin/fast-discovery-server");
  }
  try {
    run({"nodes", kPlugin, "-o", (dir / "nodes.json").string()});
    startToFirstCommand(dir);
    for (int n : counts) drive(dir, n, window);
  } catch (const std::exception& e) {
    fmt::print(stderr, "agents_bench: {}\n", e.what());
    return 1;
  }
  if (!keep_logs) fs::remove_all(dir);
  return 0;
}
