// Runs the real `canopy check` on one hostile input, generated here at test
// time so no large file is ever committed, and checks that the compiler
// answers like a compiler: no signal, the expected exit status and error code
// at a line:col, quickly, and without flooding stderr.
//
//   hostile_check CANOPY CASE WORKDIR     run one case
//   hostile_check --list                  print the case names

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;

constexpr std::size_t kTenMegabytes = std::size_t{10} << 20;
constexpr std::size_t kDeep = 100'000;
/// The compiler's whole answer to any input must take no more CPU time
/// (user + system) than this. CPU time rather than wall time, because tests
/// share two cores with parallel builds: at a load of 6 the same run took 3x
/// longer by the clock.
constexpr double kCpuLimitSeconds = 2.0;
/// Wall time allowed before the run counts as hung and is killed: only a guard against a run
/// that blocks (one that spins hits the CPU limit). Generous, because wall time is not the
/// compiler's: in a fresh-machine check at nice 19 beside other work, runs that used 0.36 s of
/// CPU were still running after 10 s and were killed.
constexpr double kWallLimitSeconds = 45.0;
/// Long lines are cut around the caret and syntax errors are capped, so the
/// whole stderr stays small whatever the input.
constexpr std::size_t kMaxStderrBytes = 64 * 1024;
/// The child's address space is capped so that a runaway allocation fails
/// fast instead of pushing a shared machine into swap.
constexpr rlim_t kAddressSpaceLimit = rlim_t{3} << 30;

/// What the input is and what `canopy check` must answer.
struct HostileCase {
  std::string name;
  std::function<std::string()> input;  ///< empty function: pass `path` as is
  int exit_status;
  /// An error code that must appear as `file:line:col: error[CODE]`; empty
  /// for exit 2 (I/O errors carry no code) or a clean exit 0.
  std::string code;
  /// When set, the first error must be at exactly this `line:col`.
  std::string position;
  /// For cases that are not generated files: what to pass to `canopy check`.
  std::string path;
};

std::string repeat(std::string_view piece, std::size_t times) {
  std::string out;
  out.reserve(piece.size() * times);
  for (std::size_t i = 0; i < times; ++i) out += piece;
  return out;
}

/// `count` bytes from a fixed seed, so a failure reproduces exactly.
std::string randomBytes(std::size_t count, unsigned max_byte) {
  std::mt19937 rng(20240611);
  std::uniform_int_distribution<unsigned> byte(0, max_byte);
  std::string out(count, '\0');
  for (char& c : out) c = static_cast<char>(byte(rng));
  return out;
}

/// A valid program with `bad` inserted where a string literal starts on
/// line 2, column 8.
std::string withBadUtf8(std::string_view bad) {
  return "tree main() {\n  Log(\"" + std::string(bad) + "\");\n}\n";
}

/// `if` chains whose last branch holds another chain, `levels` deep: the AST
/// nests `levels * branches` IfStmts while the brackets stay shallow.
std::string elseIfLattice(std::size_t levels, std::size_t branches) {
  std::string open, close;
  for (std::size_t i = 0; i < levels; ++i) {
    open += "if a {} " + repeat("else if a {}\n", branches - 1) + "else if a {\n";
    close += "} ";
  }
  return "tree main() { " + open + "Foo(); " + close + "}\n";
}

std::vector<HostileCase> allCases() {
  return {
      {"empty-file", [] { return std::string(); }, 0, "", "", ""},
      {"garbage-bytes", [] { return randomBytes(1 << 20, 255); }, 1, "E0001", "", ""},
      {"garbage-ascii-with-nul", [] { return randomBytes(1 << 20, 127); }, 1, "E0002", "", ""},
      {"utf8-stray-continuation", [] { return withBadUtf8("ab\x80"); }, 1, "E0001", "2:10", ""},
      {"utf8-overlong-slash", [] { return withBadUtf8("\xC0\xAF"); }, 1, "E0001", "2:8", ""},
      {"utf8-overlong-3-byte", [] { return withBadUtf8("\xE0\x80\xAF"); }, 1, "E0001", "2:8", ""},
      {"utf8-surrogate", [] { return withBadUtf8("\xED\xA0\x80"); }, 1, "E0001", "2:8", ""},
      {"utf8-past-u10ffff", [] { return withBadUtf8("\xF4\x90\x80\x80"); }, 1, "E0001", "2:8", ""},
      {"utf8-truncated-at-eof", [] { return std::string("const s: string = \"\xC3\xA9\xE2\x82"); },
       1, "E0001", "1:21", ""},
      {"line-10mb-identifier", [] { return repeat("a", kTenMegabytes); }, 1, "E0009", "1:1", ""},
      {"line-10mb-sum",
       [] { return "tree main() { x = " + repeat("1+", kTenMegabytes / 2) + "1; }"; }, 1, "E0009",
       "1:1", ""},
      {"line-10mb-member-chain",
       [] { return "tree main() { " + repeat("a.", kTenMegabytes / 2) + "a(); }"; }, 1, "E0009",
       "1:1", ""},
      {"line-10mb-string-literal",
       [] { return "const s: int = \"" + repeat("x", kTenMegabytes) + "\";"; }, 1, "E0009", "1:1",
       ""},
      {"line-10mb-unterminated-string",
       [] { return "const s: string = \"" + repeat("x", kTenMegabytes); }, 1, "E0009", "1:1", ""},
      {"line-10mb-unterminated-comment", [] { return "/*" + repeat("x", kTenMegabytes); }, 1,
       "E0009", "1:1", ""},
      // The same 10 MB sum over short lines passes the line limit; the
      // operator limit per statement stops it before ANTLR parses it.
      {"sum-5m-operators-over-lines",
       [] { return "tree main() { x = " + repeat("1 +\n", kTenMegabytes / 4) + "1; }"; }, 1,
       "E0006", "", ""},
      // `/*/*/` is a closed comment, so this is comments and stray `*`s.
      {"line-10mb-comment-openers", [] { return repeat("/*", kTenMegabytes / 2); }, 1, "E0009",
       "1:1", ""},
      {"nest-100k-braces", [] { return "tree main() " + repeat("{\n", kDeep); }, 1, "E0006", "",
       ""},
      {"nest-100k-parens",
       [] { return "const x: int = " + repeat("(\n", kDeep) + "1" + repeat(")\n", kDeep) + ";"; },
       1, "E0006", "", ""},
      {"nest-100k-brackets",
       [] { return "const x: int = " + repeat("[\n", kDeep) + "1" + repeat("]\n", kDeep) + ";"; },
       1, "E0006", "", ""},
      {"nest-100k-minus", [] { return "const x: int = " + repeat("-\n", kDeep) + "1;"; }, 1,
       "E0006", "", ""},
      {"nest-100k-bang", [] { return "const x: bool = " + repeat("!\n", kDeep) + "true;"; }, 1,
       "E0006", "", ""},
      {"nest-100k-invert", [] { return "tree main() { " + repeat("invert\n", kDeep) + "Foo(); }"; },
       1, "E0006", "", ""},
      {"else-if-100k-branches",
       [] { return "tree main() { if a {} " + repeat("else if a {}\n", kDeep) + "}"; }, 1, "E0006",
       "", ""},
      {"else-if-lattice-200x200", [] { return elseIfLattice(200, 200); }, 1, "E0006", "", ""},
      {"import-dev-zero", [] { return std::string("import \"/dev/zero\";\n"); }, 1, "E0008", "1:8",
       ""},
      {"check-dev-zero", {}, 2, "", "", "/dev/zero"},
      {"missing-file", {}, 2, "", "", "does/not/exist.task"},
      {"directory", {}, 2, "", "", "."},
  };
}

struct RunResult {
  bool signalled = false;
  int signal = 0;
  int exit_status = -1;
  bool killed_for_hanging = false;
  double seconds = 0;
  double cpu_seconds = 0;
  std::string stderr_text;
};

std::string readAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

RunResult runCanopy(const std::string& canopy, const std::string& input, const fs::path& err_path) {
  RunResult r;
  auto start = std::chrono::steady_clock::now();
  pid_t pid = fork();
  if (pid < 0) {
    std::perror("fork");
    std::exit(3);
  }
  if (pid == 0) {
    int dev_null = open("/dev/null", O_WRONLY);
    int err = open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (dev_null < 0 || err < 0) _exit(127);
    rlimit memory{kAddressSpaceLimit, kAddressSpaceLimit};
    setrlimit(RLIMIT_AS, &memory);
    dup2(dev_null, 1);
    dup2(err, 2);
    execl(canopy.c_str(), canopy.c_str(), "check", input.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  for (;;) {
    pid_t done = wait4(pid, &status, WNOHANG, &usage);
    double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (done == pid) {
      r.seconds = elapsed;
      break;
    }
    if (elapsed > kWallLimitSeconds && !r.killed_for_hanging) {
      r.killed_for_hanging = true;
      kill(pid, SIGKILL);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  auto seconds = [](timeval t) { return static_cast<double>(t.tv_sec) + t.tv_usec / 1e6; };
  r.cpu_seconds = seconds(usage.ru_utime) + seconds(usage.ru_stime);
  r.signalled = WIFSIGNALED(status);
  if (r.signalled) r.signal = WTERMSIG(status);
  if (WIFEXITED(status)) r.exit_status = WEXITSTATUS(status);
  r.stderr_text = readAll(err_path);
  return r;
}

/// The first `error[CODE]` line's `line:col`, or empty when there is none.
std::string firstPosition(const std::string& text, const std::string& code) {
  std::smatch m;
  std::regex pattern(":([0-9]+):([0-9]+): error\\[" + code + "\\]");
  if (!std::regex_search(text, m, pattern)) return {};
  return m[1].str() + ":" + m[2].str();
}

std::string headOf(const std::string& text) {
  constexpr std::size_t kShown = 2000;
  if (text.size() <= kShown) return text;
  return text.substr(0, kShown) + "\n... (" + std::to_string(text.size()) + " bytes in all)\n";
}

int runCase(const std::string& canopy, const HostileCase& c, const fs::path& work_dir) {
  fs::create_directories(work_dir);
  std::string input_path = c.path;
  fs::path generated;
  if (c.input) {
    generated = work_dir / (c.name + ".task");
    std::ofstream(generated, std::ios::binary) << c.input();
    input_path = generated.string();
  }
  fs::path err_path = work_dir / (c.name + ".stderr");
  RunResult r = runCanopy(canopy, input_path, err_path);

  std::vector<std::string> failures;
  if (r.killed_for_hanging) {
    failures.push_back("still running after " + std::to_string(kWallLimitSeconds) + " s, killed");
  } else if (r.signalled) {
    failures.push_back("killed by signal " + std::to_string(r.signal) + " (" + strsignal(r.signal) +
                       ")");
  } else if (r.exit_status != c.exit_status) {
    failures.push_back("exit status " + std::to_string(r.exit_status) + ", expected " +
                       std::to_string(c.exit_status));
  }
  if (!c.code.empty()) {
    std::string at = firstPosition(r.stderr_text, c.code);
    if (at.empty()) {
      failures.push_back("stderr has no `FILE:LINE:COL: error[" + c.code + "]`");
    } else if (!c.position.empty() && at != c.position) {
      failures.push_back("error[" + c.code + "] at " + at + ", expected " + c.position);
    }
  } else if (c.exit_status == 0 && !r.stderr_text.empty()) {
    failures.push_back("a clean run printed to stderr");
  } else if (c.exit_status == 2 && r.stderr_text.find("canopy: error: ") == std::string::npos) {
    failures.push_back("stderr has no `canopy: error: ` line");
  }
  if (r.cpu_seconds > kCpuLimitSeconds) {
    failures.push_back("took " + std::to_string(r.cpu_seconds) + " s of CPU, limit " +
                       std::to_string(kCpuLimitSeconds) + " s");
  }
  if (r.stderr_text.size() > kMaxStderrBytes) {
    failures.push_back("stderr is " + std::to_string(r.stderr_text.size()) + " bytes, limit " +
                       std::to_string(kMaxStderrBytes));
  }

  std::cout << "case " << c.name << ": " << canopy << " check " << input_path << "\n"
            << "  exit " << r.exit_status << ", " << r.seconds << " s wall, " << r.cpu_seconds
            << " s CPU, stderr " << r.stderr_text.size() << " bytes\n";
  if (failures.empty()) {
    if (!generated.empty()) fs::remove(generated);
    fs::remove(err_path);
    return 0;
  }
  for (const std::string& f : failures) std::cout << "FAIL: " << f << "\n";
  std::cout << "--- stderr ---\n" << headOf(r.stderr_text) << "--------------\n";
  if (!generated.empty()) std::cout << "input kept at " << generated << "\n";
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<HostileCase> cases = allCases();
  if (argc == 2 && std::string(argv[1]) == "--list") {
    for (const HostileCase& c : cases) std::cout << c.name << "\n";
    return 0;
  }
  if (argc != 4) {
    std::cerr << "usage: hostile_check CANOPY CASE WORKDIR | hostile_check --list\n";
    return 2;
  }
  for (const HostileCase& c : cases) {
    if (c.name == argv[2]) return runCase(argv[1], c, argv[3]);
  }
  std::cerr << "hostile_check: no case named `" << argv[2] << "`\n";
  return 2;
}
