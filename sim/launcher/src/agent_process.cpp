#include "canopy/sim_launcher/agent_process.h"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <deque>
#include <fstream>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace canopy::sim_launcher {
namespace {

/// The process groups of the running agents, for killAllAgents(); 0 marks a free entry.
constexpr std::size_t kMaxAgents = 4096;
std::atomic<pid_t> g_running[kMaxAgents];

void track(pid_t pid) {
  for (std::atomic<pid_t>& slot : g_running) {
    pid_t free = 0;
    if (slot.compare_exchange_strong(free, pid)) return;
  }
}

void untrack(pid_t pid) {
  for (std::atomic<pid_t>& slot : g_running) {
    pid_t expected = pid;
    if (slot.compare_exchange_strong(expected, 0)) return;
  }
}

ExitStatus fromWaitStatus(int status, const rusage& usage) {
  ExitStatus e;
  if (WIFEXITED(status)) e.code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) e.signal = WTERMSIG(status);
  auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + t.tv_usec * 1e-6; };
  e.cpu_seconds = seconds(usage.ru_utime) + seconds(usage.ru_stime);
  e.max_rss_kb = usage.ru_maxrss;
  return e;
}

/// posix_spawn's file actions and attributes, released on every path.
struct SpawnSetup {
  posix_spawn_file_actions_t actions;
  posix_spawnattr_t attributes;
  SpawnSetup() {
    posix_spawn_file_actions_init(&actions);
    posix_spawnattr_init(&attributes);
  }
  ~SpawnSetup() {
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attributes);
  }
};

}  // namespace

void killAllAgents() noexcept {
  for (std::atomic<pid_t>& slot : g_running) {
    const pid_t pid = slot.load();
    if (pid > 0) ::kill(-pid, SIGKILL);
  }
}

std::string ExitStatus::describe() const {
  if (signal != 0) return std::string("killed by ") + ::strsignal(signal);
  return "exit status " + std::to_string(code);
}

AgentProcess::AgentProcess(std::string host, AgentCommand command)
    : host_(std::move(host)), command_(std::move(command)) {}

AgentProcess::~AgentProcess() {
  if (running()) kill();
}

void AgentProcess::start() {
  if (running()) throw std::runtime_error("agent " + host_ + " is already running");
  SpawnSetup setup;
  const int flags = O_WRONLY | O_CREAT | O_TRUNC;
  int control[2] = {-1, -1};
  if (command_.control_pipe) {
    // Close-on-exec both: only the child's dup as its stdin survives, so no other agent inherits
    // the write end (which would keep the pipe open after this launcher closed it).
    if (::pipe2(control, O_CLOEXEC) != 0) {
      throw std::runtime_error("cannot make the control pipe of " + host_ + ": " +
                               std::strerror(errno));
    }
    posix_spawn_file_actions_adddup2(&setup.actions, control[0], 0);
  } else {
    posix_spawn_file_actions_addopen(&setup.actions, 0, "/dev/null", O_RDONLY, 0);
  }
  posix_spawn_file_actions_addopen(&setup.actions, 1, command_.stdout_path.c_str(), flags, 0644);
  posix_spawn_file_actions_addopen(&setup.actions, 2, command_.stderr_path.c_str(), flags, 0644);
  // Its own process group: the terminal's SIGINT goes to `canopy sim` only, and a power cut
  // kills whatever the agent may have started.
  posix_spawnattr_setpgroup(&setup.attributes, 0);
  sigset_t defaults;
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  sigaddset(&defaults, SIGPIPE);
  posix_spawnattr_setsigdefault(&setup.attributes, &defaults);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&setup.attributes, &none);
  posix_spawnattr_setflags(&setup.attributes,
                           POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK);

  std::vector<char*> argv;
  argv.push_back(command_.executable.data());
  for (std::string& a : command_.args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int error = ::posix_spawn(&pid, command_.executable.c_str(), &setup.actions,
                                  &setup.attributes, argv.data(), environ);
  if (control[0] >= 0) ::close(control[0]);
  if (error != 0 && control[1] >= 0) ::close(control[1]);
  if (error != 0) {
    throw std::runtime_error("cannot start the agent for " + host_ + " (" + command_.executable +
                             "): " + std::strerror(error));
  }
  pid_ = pid;
  control_ = control[1];
  ready_ = false;
  track(pid);
}

bool AgentProcess::send(const std::string& line) {
  if (control_ < 0 || !running()) return false;
  const std::string text = line + '\n';
  // A write to a pipe whose reader has gone raises SIGPIPE, which would end the launcher: block
  // it for this thread while writing, and take one that was raised.
  sigset_t pipe_signal, old;
  sigemptyset(&pipe_signal);
  sigaddset(&pipe_signal, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_signal, &old);
  const bool ok = ::write(control_, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  if (!ok) {
    // A SIGPIPE raised for this thread is pending: take it before unblocking.
    const timespec none = {0, 0};
    sigtimedwait(&pipe_signal, nullptr, &none);
  }
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  return ok;
}

void AgentProcess::ended() {
  untrack(pid_);
  pid_ = -1;
  if (control_ >= 0) ::close(control_);
  control_ = -1;
}

bool AgentProcess::ready() {
  if (ready_) return true;
  std::ifstream out(command_.stdout_path);
  const std::string expected = "canopy-agent: ready host=" + host_;
  for (std::string line; std::getline(out, line);) {
    const bool found = command_.ready_text.empty()
                           ? line == expected
                           : line.find(command_.ready_text) != std::string::npos;
    if (found) return ready_ = true;
  }
  return false;
}

bool AgentProcess::waitReady(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!ready()) {
    if (poll() || std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

void AgentProcess::signal(int signal) {
  if (running()) ::kill(-pid_, signal);
}

std::optional<ExitStatus> AgentProcess::poll() {
  if (!running()) return std::nullopt;
  int status = 0;
  rusage usage = {};
  const pid_t r = ::wait4(pid_, &status, WNOHANG, &usage);
  if (r != pid_) return std::nullopt;
  ended();
  last_exit_ = fromWaitStatus(status, usage);
  return last_exit_;
}

std::optional<ExitStatus> AgentProcess::wait(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (running()) {
    if (auto e = poll()) return e;
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return last_exit_;
}

ExitStatus AgentProcess::kill() {
  if (!running()) return last_exit_.value_or(ExitStatus{});
  const pid_t pid = pid_;
  ::kill(-pid, SIGKILL);
  int status = 0;
  rusage usage = {};
  while (::wait4(pid, &status, 0, &usage) < 0 && errno == EINTR) {
  }
  ended();
  last_exit_ = fromWaitStatus(status, usage);
  return *last_exit_;
}

std::string AgentProcess::stderrTail(std::size_t max_lines) const {
  std::ifstream in(command_.stderr_path);
  std::deque<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    lines.push_back(line);
    if (lines.size() > max_lines) lines.pop_front();
  }
  std::string text;
  for (const std::string& l : lines) text += "  " + l + '\n';
  return text;
}

}  // namespace canopy::sim_launcher
