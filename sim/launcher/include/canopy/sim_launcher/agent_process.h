#pragma once

/// One `canopy agent` child process of a simulation: started with posix_spawn in its own process
/// group (so a Ctrl-C on the terminal reaches only `canopy sim`, which then decides), its stdout
/// and stderr written to files in the report folder. "Ready" is the agent's one line
/// `canopy-agent: ready host=NAME` on stdout (the agent contract); a simulated power cut is
/// SIGKILL to the group, a clean stop SIGINT. The launcher's discovery server is one too, with its
/// own ready text.

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace canopy::sim_launcher {

struct AgentCommand {
  std::string executable;         ///< The `canopy-agent` program.
  std::vector<std::string> args;  ///< Without argv[0]: {"agent", BUNDLE, "--host", NAME, ...}.
  std::string stdout_path;        ///< Truncated at each start.
  std::string stderr_path;
  /// Text a line of stdout contains once the process is ready; empty: the agent's ready line.
  std::string ready_text;
  /// Give the child a pipe as its standard input, for send() (the power switches of an agent
  /// that carries several robots); otherwise it reads /dev/null.
  bool control_pipe = false;
};

/// How a child ended: an exit status or the signal that killed it.
struct ExitStatus {
  int code = 0;  ///< Valid when signal == 0.
  int signal = 0;
  double cpu_seconds = 0;  ///< User + system time of the run (wait4's rusage).
  long max_rss_kb = 0;     ///< Peak resident memory of the run.
  std::string describe() const;
};

class AgentProcess {
 public:
  AgentProcess(std::string host, AgentCommand command);
  ~AgentProcess();  ///< SIGKILLs a child that is still running and reaps it.
  AgentProcess(const AgentProcess&) = delete;
  AgentProcess& operator=(const AgentProcess&) = delete;

  const std::string& host() const { return host_; }
  const AgentCommand& command() const { return command_; }
  /// Replaces the command for the next start() (a restarted robot writes new log files).
  void setCommand(AgentCommand command) { command_ = std::move(command); }

  /// Spawns the child. Throws std::runtime_error when it cannot be started.
  void start();
  /// Waits until the child printed its ready line; false on timeout or when it exited first.
  bool waitReady(std::chrono::milliseconds timeout);
  /// Whether the ready line is in its stdout file (does not block).
  bool ready();

  /// Sends `signal` to the child's process group.
  void signal(int signal);
  /// Writes `line` and a newline to the child's control pipe; false when it has none or the
  /// child is gone.
  bool send(const std::string& line);
  /// Reaps the child if it has exited; returns its status then.
  std::optional<ExitStatus> poll();
  /// Waits up to `timeout` for the child to exit.
  std::optional<ExitStatus> wait(std::chrono::milliseconds timeout);
  /// SIGKILL and reap: the simulated power cut.
  ExitStatus kill();

  bool running() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }
  /// The status of the last run that ended, if any.
  const std::optional<ExitStatus>& lastExit() const { return last_exit_; }
  /// The last lines of its stderr file, for error messages.
  std::string stderrTail(std::size_t max_lines = 8) const;

 private:
  std::string host_;
  AgentCommand command_;
  /// Ends a run: the control pipe is closed, the child forgotten.
  void ended();

  pid_t pid_ = -1;
  int control_ = -1;  ///< The write end of the child's stdin, with control_pipe.
  bool ready_ = false;
  std::optional<ExitStatus> last_exit_;
};

/// SIGKILLs the process group of every agent still running in this process. Async-signal-safe:
/// for a std::terminate or fatal-signal handler, so a launcher that dies does not leave its
/// agents running (they are in their own process groups and would not notice).
void killAllAgents() noexcept;

}  // namespace canopy::sim_launcher
