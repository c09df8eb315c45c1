#pragma once

// SIGINT and SIGTERM as an ordinary callback. The signal handler only writes the signal number
// to a pipe (write(2) is async-signal-safe, whichever thread the kernel picks); a thread reads
// the pipe and calls `on_signal`, where the agent may lock, log and stop its tick loop.

#include <functional>
#include <thread>

namespace canopy::agent {

class ShutdownSignal {
 public:
  /// Installs the handlers; one instance per process at a time.
  explicit ShutdownSignal(std::function<void(int signal)> on_signal);
  /// Restores the previous handlers and joins the thread.
  ~ShutdownSignal();
  ShutdownSignal(const ShutdownSignal&) = delete;
  ShutdownSignal& operator=(const ShutdownSignal&) = delete;

 private:
  std::function<void(int)> on_signal_;
  int pipe_[2] = {-1, -1};
  std::thread reader_;
};

}  // namespace canopy::agent
