#pragma once

// A canopy_dds_peer child process whose output lines (stdout and stderr) the test waits for,
// with timeouts.

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

namespace canopy::dds::testing {

class PeerProcess {
 public:
  explicit PeerProcess(std::vector<std::string> args)
      : PeerProcess(CANOPY_DDS_PEER, std::move(args)) {}
  /// Runs `program` (a path) with `args`; `env` entries ("NAME=value") are added to its
  /// environment; `prefix` (e.g. {"ip", "netns", "exec", "ns1"}) runs it through another program.
  PeerProcess(std::string program, std::vector<std::string> args, std::vector<std::string> env = {},
              std::vector<std::string> prefix = {}) {
    int out[2];
    if (pipe(out) != 0) throw std::runtime_error("pipe failed");
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      dup2(out[1], STDOUT_FILENO);
      dup2(out[1], STDERR_FILENO);  // logged drop reasons are lines a test may wait for
      close(out[0]);
      close(out[1]);
      for (auto& e : env) putenv(e.data());
      std::vector<char*> argv;
      for (auto& a : prefix) argv.push_back(a.data());
      argv.push_back(program.data());
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execvp(argv[0], argv.data());
      _exit(127);
    }
    close(out[1]);
    fd_ = out[0];
  }
  ~PeerProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    close(fd_);
  }
  PeerProcess(const PeerProcess&) = delete;
  PeerProcess& operator=(const PeerProcess&) = delete;

  /// True if a line containing `part` was printed already or comes within `timeout`.
  bool sawLineContaining(const std::string& part, std::chrono::milliseconds timeout) {
    const auto has = [&](const std::string& l) { return l.find(part) != std::string::npos; };
    for (const auto& l : lines_) {
      if (has(l)) return true;
    }
    return waitUntil(has, timeout);
  }
  /// True if a line equal to `line` was printed already or comes within `timeout`.
  bool sawLine(const std::string& line, std::chrono::milliseconds timeout) {
    for (const auto& l : lines_) {
      if (l == line) return true;
    }
    return waitForLine(line, timeout);
  }
  /// Waits for a new line equal to `line`; false on timeout or end of output.
  bool waitForLine(const std::string& line, std::chrono::milliseconds timeout) {
    return waitUntil([&](const std::string& l) { return l == line; }, timeout);
  }
  const std::vector<std::string>& lines() const { return lines_; }
  void killHard() {
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  /// Waits for the process to exit; its exit code, -1 if a signal ended it.
  int wait() {
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

 private:
  template <class Match>
  bool waitUntil(const Match& match, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      for (auto pos = buffer_.find('\n'); pos != std::string::npos; pos = buffer_.find('\n')) {
        std::string got = buffer_.substr(0, pos);
        buffer_.erase(0, pos + 1);
        lines_.push_back(got);
        if (match(got)) return true;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return false;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) return false;
      char chunk[512];
      const ssize_t n = read(fd_, chunk, sizeof chunk);
      if (n <= 0) return false;
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }

  pid_t pid_ = -1;
  int fd_ = -1;
  std::string buffer_;
  std::vector<std::string> lines_;
};

}  // namespace canopy::dds::testing
