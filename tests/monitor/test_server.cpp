// The monitor's server with the real page and a producer that broadcasts a whole-state frame of
// `--frame-bytes` bytes at `--rate` per second, for the hostile-client tests and the bench
// (hostile_test.py, bench/monitor/). Prints "port N" once serving; on end of stdin prints the
// server's counters as one JSON line for every line it reads on stdin, and exits at its end.

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "canopy/monitor/page_files.h"
#include "canopy/monitor/web_server.h"

int main(int argc, char** argv) {
  double rate = 10;
  std::size_t frame_bytes = 20'000;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    if (key == "--rate") rate = std::atof(argv[i + 1]);
    if (key == "--frame-bytes") frame_bytes = static_cast<std::size_t>(std::atol(argv[i + 1]));
  }
  canopy::monitor::WebServerOptions options;
  options.log = [](const std::string& line) { std::cerr << line << '\n'; };
  canopy::monitor::WebServer server(options, canopy::monitor::pageFiles(), {},
                                    [] { return std::string(R"({"type":"fleet"})"); });
  std::cout << "port " << server.port() << std::endl;
  std::atomic<bool> stop{false};
  std::thread producer([&] {
    const auto period = std::chrono::duration<double>(1.0 / rate);
    auto next = std::chrono::steady_clock::now();
    for (std::uint64_t seq = 1; !stop; ++seq) {
      nlohmann::json frame = {{"type", "state"}, {"seq", seq}};
      const std::size_t head = frame.dump().size() + 10;
      frame["pad"] = std::string(frame_bytes > head ? frame_bytes - head : 0, 'x');
      server.broadcast(frame.dump());
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      std::this_thread::sleep_until(next);
    }
  });
  std::string line;
  while (std::getline(std::cin, line)) {
    const canopy::monitor::WebServerStats s = server.stats();
    std::cout << nlohmann::json{{"http_requests", s.http_requests},
                                {"bad_requests", s.bad_requests},
                                {"not_found", s.not_found},
                                {"frames_sent", s.frames_sent},
                                {"frames_dropped", s.frames_dropped},
                                {"refused_writes", s.refused_writes},
                                {"websocket_clients", s.websocket_clients},
                                {"connections", s.connections}}
                     .dump()
              << std::endl;
  }
  stop = true;
  producer.join();
  return 0;
}
