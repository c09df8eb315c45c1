#pragma once

// A child process (a `canopy agent`, a compiler run, a discovery server) whose stdout and
// stderr the test reads line by line, waiting with timeouts. Both pipes are drained together, so
// a chatty stderr never blocks the child.

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace canopy::agent::testing {

class ChildProcess {
 public:
  /// Runs `program` with `args` in `cwd` (empty: the test's own).
  ChildProcess(const std::string& program, std::vector<std::string> args,
               const std::filesystem::path& cwd = {}) {
    int in[2], out[2], err[2];
    if (pipe(in) != 0 || pipe(out) != 0 || pipe(err) != 0) throw std::runtime_error("pipe failed");
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      dup2(in[0], STDIN_FILENO);
      dup2(out[1], STDOUT_FILENO);
      dup2(err[1], STDERR_FILENO);
      for (int fd : {in[0], in[1], out[0], out[1], err[0], err[1]}) close(fd);
      if (!cwd.empty() && chdir(cwd.c_str()) != 0) _exit(126);
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(program.c_str()));
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(program.c_str(), argv.data());
      _exit(127);
    }
    close(in[0]);
    close(out[1]);
    close(err[1]);
    stdin_ = in[1];
    streams_[0].fd = out[0];
    streams_[1].fd = err[0];
  }
  ~ChildProcess() {
    if (!reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    for (auto& s : streams_) close(s.fd);
    close(stdin_);
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  /// Writes `text` to the child's standard input.
  bool send(const std::string& text) {
    return ::write(stdin_, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  }

  /// Waits for a stdout line equal to `line` (seen before or within `timeout`).
  bool waitForLine(const std::string& line, std::chrono::milliseconds timeout) {
    return waitFor(0, line, true, timeout);
  }
  /// Waits until `n` stdout lines equal `line` have been read.
  bool waitForCount(const std::string& line, int n, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (count(line) < n) {
      if (std::chrono::steady_clock::now() >= deadline || !streams_[0].open) return false;
      pump(std::chrono::milliseconds(50));
    }
    return true;
  }
  /// Waits for a stderr line containing `text`.
  bool waitForError(const std::string& text, std::chrono::milliseconds timeout) {
    return waitFor(1, text, false, timeout);
  }
  /// How many stdout lines equal `line`, of those read so far.
  int count(const std::string& line) {
    pump(std::chrono::milliseconds(0));
    int n = 0;
    for (const auto& l : streams_[0].lines) n += l == line ? 1 : 0;
    return n;
  }
  const std::vector<std::string>& outLines() { return streams_[0].lines; }
  /// Everything read from stderr so far, for failure messages.
  std::string errText() {
    pump(std::chrono::milliseconds(0));
    std::string all;
    for (const auto& l : streams_[1].lines) all += l + "\n";
    return all + streams_[1].partial;
  }

  void signal(int sig) {
    if (!reaped_) kill(pid_, sig);
  }
  void killHard() {
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    reaped_ = true;
  }
  /// The exit code, -1 if a signal ended it, -2 on timeout (the child keeps running).
  int wait(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      int status = 0;
      const pid_t r = waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        reaped_ = true;
        pump(std::chrono::milliseconds(0));
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      if (std::chrono::steady_clock::now() >= deadline) return -2;
      pump(std::chrono::milliseconds(20));
    }
  }

 private:
  struct Stream {
    int fd = -1;
    std::string partial;
    std::vector<std::string> lines;
    bool open = true;
  };

  bool matches(const Stream& s, std::size_t from, const std::string& text, bool exact) const {
    for (std::size_t i = from; i < s.lines.size(); ++i) {
      if (exact ? s.lines[i] == text : s.lines[i].find(text) != std::string::npos) return true;
    }
    return false;
  }

  bool waitFor(int which, const std::string& text, bool exact, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::size_t checked = 0;
    for (;;) {
      Stream& s = streams_[which];
      if (matches(s, checked, text, exact)) return true;
      checked = s.lines.size();
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0 || (!streams_[0].open && !streams_[1].open)) return false;
      pump(left);
    }
  }

  /// Reads whatever either pipe has, waiting up to `timeout` for the first byte.
  void pump(std::chrono::milliseconds timeout) {
    // A closed pipe would report POLLHUP forever: leave it out (poll ignores negative fds).
    pollfd p[2] = {{streams_[0].open ? streams_[0].fd : -1, POLLIN, 0},
                   {streams_[1].open ? streams_[1].fd : -1, POLLIN, 0}};
    if (::poll(p, 2, static_cast<int>(timeout.count())) <= 0) return;
    for (int i = 0; i < 2; ++i) {
      if (!(p[i].revents & (POLLIN | POLLHUP)) || !streams_[i].open) continue;
      char chunk[4096];
      const ssize_t n = read(streams_[i].fd, chunk, sizeof chunk);
      if (n <= 0) {
        streams_[i].open = false;
        continue;
      }
      Stream& s = streams_[i];
      s.partial.append(chunk, static_cast<std::size_t>(n));
      for (auto pos = s.partial.find('\n'); pos != std::string::npos; pos = s.partial.find('\n')) {
        s.lines.push_back(s.partial.substr(0, pos));
        s.partial.erase(0, pos + 1);
      }
    }
  }

  pid_t pid_ = -1;
  int stdin_ = -1;
  bool reaped_ = false;
  Stream streams_[2];
};

}  // namespace canopy::agent::testing
