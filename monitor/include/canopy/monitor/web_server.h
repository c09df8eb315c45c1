#pragma once

/// The monitor's HTTP and WebSocket server (Boost.Beast on one Asio thread; docs/monitor.md).
///
/// It serves a fixed table of files (the embedded page, page_files.h) and a few read-only API
/// paths answered by a handler, and pushes frames to every WebSocket client at `/ws`. It is
/// read-only: a message a client sends over its WebSocket is refused (counted, logged, answered
/// with an error frame, and the socket closed with 1008 "policy violation").
///
/// Hostile clients are bounded: a request's line and headers together are at most
/// `header_limit` bytes and it has no body (400 otherwise); a request must arrive within
/// `request_timeout`; paths are matched exactly against the table, and any path with `..`, a
/// percent sign or a backslash is 404. A slow or silent WebSocket client never holds up the
/// others or the producer: broadcast() only posts to the server's thread, and each client keeps
/// at most one frame waiting behind the one being written — a newer frame replaces a waiting one
/// (a drop) — so frames must be whole states, not deltas.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace canopy::monitor {

struct WebServerOptions {
  std::string bind = "127.0.0.1";
  std::uint16_t port = 0;  ///< 0: any free port (port() says which).
  std::size_t header_limit = 8192;
  std::size_t max_connections = 256;  ///< HTTP and WebSocket together; more are closed at once.
  std::uint32_t request_timeout_ms = 10'000;
  /// Where refused writes and bad requests are logged; empty: nowhere.
  std::function<void(const std::string&)> log;
};

struct StaticFile {
  std::string_view path;  ///< "/", "/monitor.js".
  std::string_view content_type;
  std::string_view body;
};

struct HttpReply {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
};

struct WebServerStats {
  std::uint64_t http_requests = 0;
  std::uint64_t bad_requests = 0;  ///< Answered 400.
  std::uint64_t not_found = 0;     ///< Answered 404.
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_dropped = 0;  ///< Replaced before a slow client took them.
  std::uint64_t refused_writes = 0;  ///< Messages clients sent over a WebSocket.
  std::size_t websocket_clients = 0;
  std::size_t connections = 0;
};

class WebServer {
 public:
  /// Answers a GET of a path under /api/ (with its query): nullopt is 404. Runs on the server's
  /// thread, so it must be quick.
  using ApiHandler =
      std::function<std::optional<HttpReply>(std::string_view path, std::string_view query)>;
  /// The frame a WebSocket client gets first, when it connects; empty: none.
  using Welcome = std::function<std::string()>;

  /// Binds and starts the server's thread. Throws std::runtime_error when the address cannot
  /// be bound.
  WebServer(WebServerOptions options, std::vector<StaticFile> files, ApiHandler api,
            Welcome welcome);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  std::uint16_t port() const;
  /// Queues `frame` (a whole state) for every WebSocket client; never blocks. Any thread.
  void broadcast(std::string frame);
  /// Any thread; waits for the server's thread.
  WebServerStats stats() const;

  class Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

/// The request path with its query cut off, if it is one the server may look up: no `..`
/// segment, no percent sign, no backslash, no NUL, starting with '/'. nullopt: answer 404.
std::optional<std::string_view> safePath(std::string_view target);

}  // namespace canopy::monitor
