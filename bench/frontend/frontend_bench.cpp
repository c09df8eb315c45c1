// The front-end benchmark: parse + check throughput and peak memory on
// generated programs of 1k, 10k and 100k lines, against ANTLR lex+parse
// alone on the same text. Run on demand, not by ctest:
//
//   frontend_bench                      the table (median of 7 runs each)
//   frontend_bench --runs 9 1000 50000  other sizes and run counts
//   frontend_bench --generate 10000     print a generated program
//
// Every measurement runs in a fresh child process, so its peak RSS
// (`ru_maxrss` from wait4) belongs to that one measurement alone.

#include <malloc.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "antlr_baseline.h"
#include "canopy/compiler/compilation.h"
#include "program_generator.h"

namespace {

using canopy::bench::antlrLexAndParse;
using canopy::bench::generateProgram;

enum class Mode { Baseline, FrontEnd, AntlrOnly };

/// What one child reports back through its pipe.
struct ChildReport {
  double parse_seconds = 0;          ///< parseText, or ANTLR lex+parse for AntlrOnly
  double total_seconds = 0;          ///< parse + check
  double cpu_seconds = 0;            ///< user + system time of the whole measurement
  std::size_t heap_after_parse = 0;  ///< bytes malloc still holds after parseText
  std::size_t errors = 0;
};

struct Measurement {
  ChildReport report;
  double max_rss_mb = 0;
};

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::size_t heapInUse() {
  struct mallinfo2 m = mallinfo2();
  return m.uordblks + m.hblkhd;
}

double cpuSecondsSoFar() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  auto seconds = [](timeval t) { return static_cast<double>(t.tv_sec) + t.tv_usec / 1e6; };
  return seconds(u.ru_utime) + seconds(u.ru_stime);
}

ChildReport measureInChild(Mode mode, const std::string& text) {
  ChildReport r;
  double cpu_start = cpuSecondsSoFar();
  auto start = std::chrono::steady_clock::now();
  if (mode == Mode::AntlrOnly) {
    r.errors = antlrLexAndParse(text);
    r.parse_seconds = r.total_seconds = secondsSince(start);
  } else if (mode == Mode::FrontEnd) {
    canopy::Compilation compilation;
    compilation.parseText("bench.task", text);
    r.parse_seconds = secondsSince(start);
    r.heap_after_parse = heapInUse();
    compilation.check();
    r.total_seconds = secondsSince(start);
    r.errors = compilation.diags().errorCount();
  }
  r.cpu_seconds = cpuSecondsSoFar() - cpu_start;
  return r;
}

Measurement measure(Mode mode, const std::string& text) {
  int fds[2];
  if (pipe(fds) != 0) {
    std::perror("pipe");
    std::exit(2);
  }
  pid_t pid = fork();
  if (pid < 0) {
    std::perror("fork");
    std::exit(2);
  }
  if (pid == 0) {
    close(fds[0]);
    ChildReport r = measureInChild(mode, text);
    bool ok = write(fds[1], &r, sizeof r) == static_cast<ssize_t>(sizeof r);
    _exit(ok ? 0 : 1);
  }
  close(fds[1]);
  Measurement m;
  bool got = read(fds[0], &m.report, sizeof m.report) == static_cast<ssize_t>(sizeof m.report);
  close(fds[0]);
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  if (!got || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::cerr << "frontend_bench: a measurement child failed\n";
    std::exit(2);
  }
  m.max_rss_mb = static_cast<double>(usage.ru_maxrss) / 1024.0;
  return m;
}

template <typename F>
double median(const std::vector<Measurement>& ms, F field) {
  std::vector<double> v;
  for (const Measurement& m : ms) v.push_back(field(m));
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

std::vector<Measurement> repeatMeasure(Mode mode, const std::string& text, int runs) {
  std::vector<Measurement> out;
  for (int i = 0; i < runs; ++i) out.push_back(measure(mode, text));
  return out;
}

std::string loadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string one, five, fifteen;
  in >> one >> five >> fifteen;
  return one + " " + five + " " + fifteen;
}

void benchmark(const std::vector<std::size_t>& sizes, int runs) {
  std::cout << "load average before: " << loadAverage() << "\n";
  std::cout << "median of " << runs << " runs, each in a fresh process\n\n";
  std::cout << "| lines | KB | front end s | of which parse s | front end CPU s | lines per CPU s"
               " | ANTLR lex+parse s | ANTLR CPU s | ANTLR lines per CPU s | peak RSS front end MB"
               " | peak RSS ANTLR MB | heap after parse MB |\n"
               "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  double baseline_rss = median(repeatMeasure(Mode::Baseline, "", runs),
                               [](const Measurement& m) { return m.max_rss_mb; });
  for (std::size_t target : sizes) {
    std::string text = generateProgram(target);
    std::size_t lines = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
    Measurement check = measure(Mode::FrontEnd, text);
    if (check.report.errors != 0) {
      std::cerr << "frontend_bench: the generated " << lines << "-line program has "
                << check.report.errors << " errors; see `frontend_bench --generate " << target
                << "`\n";
      std::exit(2);
    }
    auto front = repeatMeasure(Mode::FrontEnd, text, runs);
    auto antlr = repeatMeasure(Mode::AntlrOnly, text, runs);
    double front_s = median(front, [](const Measurement& m) { return m.report.total_seconds; });
    double parse_s = median(front, [](const Measurement& m) { return m.report.parse_seconds; });
    double antlr_s = median(antlr, [](const Measurement& m) { return m.report.total_seconds; });
    double front_cpu = median(front, [](const Measurement& m) { return m.report.cpu_seconds; });
    double antlr_cpu = median(antlr, [](const Measurement& m) { return m.report.cpu_seconds; });
    double front_rss = median(front, [](const Measurement& m) { return m.max_rss_mb; });
    double antlr_rss = median(antlr, [](const Measurement& m) { return m.max_rss_mb; });
    double heap_mb = median(front, [](const Measurement& m) {
      return static_cast<double>(m.report.heap_after_parse) / (1 << 20);
    });
    auto per_second = [lines](double s) { return static_cast<double>(lines) / s; };
    std::printf(
        "| %zu | %zu | %.3f | %.3f | %.3f | %.0f | %.3f | %.3f | %.0f | %.1f | %.1f | %.1f |\n",
        lines, text.size() / 1024, front_s, parse_s, front_cpu, per_second(front_cpu), antlr_s,
        antlr_cpu, per_second(antlr_cpu), front_rss, antlr_rss, heap_mb);
    std::fflush(stdout);
  }
  std::cout << "\npeak RSS of an idle child (the benchmark's own baseline): " << baseline_rss
            << " MB\nload average after: " << loadAverage() << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.size() == 2 && args[0] == "--generate") {
    std::cout << generateProgram(std::stoul(args[1]));
    return 0;
  }
  int runs = 7;
  std::vector<std::size_t> sizes;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--runs" && i + 1 < args.size()) {
      runs = std::max(1, std::stoi(args[++i]));
    } else if (!args[i].empty() && std::isdigit(static_cast<unsigned char>(args[i][0]))) {
      sizes.push_back(std::stoul(args[i]));
    } else {
      std::cerr
          << "usage: frontend_bench [--runs N] [LINES...] | frontend_bench --generate LINES\n";
      return 2;
    }
  }
  if (sizes.empty()) sizes = {1'000, 10'000, 100'000};
  benchmark(sizes, runs);
  return 0;
}
