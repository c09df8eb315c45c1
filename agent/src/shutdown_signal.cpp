#include "shutdown_signal.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <stdexcept>

namespace canopy::agent {

namespace {

int g_write_end = -1;
struct sigaction g_previous_int, g_previous_term;

void onSignal(int signal) {
  const int saved = errno;
  const unsigned char byte = static_cast<unsigned char>(signal);
  [[maybe_unused]] const ssize_t n = write(g_write_end, &byte, 1);
  errno = saved;
}

}  // namespace

ShutdownSignal::ShutdownSignal(std::function<void(int)> on_signal)
    : on_signal_(std::move(on_signal)) {
  if (pipe2(pipe_, O_CLOEXEC) != 0) throw std::runtime_error("cannot create the signal pipe");
  g_write_end = pipe_[1];
  reader_ = std::thread([this] {
    unsigned char byte = 0;
    for (;;) {
      const ssize_t n = read(pipe_[0], &byte, 1);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0 || byte == 0) return;  // 0: the destructor's wake-up
      on_signal_(byte);
    }
  });
  struct sigaction action {};
  action.sa_handler = onSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  sigaction(SIGINT, &action, &g_previous_int);
  sigaction(SIGTERM, &action, &g_previous_term);
}

ShutdownSignal::~ShutdownSignal() {
  sigaction(SIGINT, &g_previous_int, nullptr);
  sigaction(SIGTERM, &g_previous_term, nullptr);
  const unsigned char stop = 0;
  [[maybe_unused]] const ssize_t n = write(pipe_[1], &stop, 1);
  reader_.join();
  g_write_end = -1;
  close(pipe_[0]);
  close(pipe_[1]);
}

}  // namespace canopy::agent
