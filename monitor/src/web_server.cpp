#include "canopy/monitor/web_server.h"

#include <fmt/format.h>

#include <array>
#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <future>
#include <set>
#include <stdexcept>
#include <thread>
#include <utility>

namespace canopy::monitor {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using Tcp = net::ip::tcp;

namespace {

/// Counters any thread may read while the server's thread writes them.
struct Counters {
  std::atomic<std::uint64_t> http_requests{0};
  std::atomic<std::uint64_t> bad_requests{0};
  std::atomic<std::uint64_t> not_found{0};
  std::atomic<std::uint64_t> frames_sent{0};
  std::atomic<std::uint64_t> frames_dropped{0};
  std::atomic<std::uint64_t> refused_writes{0};
  std::atomic<std::size_t> websocket_clients{0};
  std::atomic<std::size_t> connections{0};
};

/// A connection counted while it lives.
class ConnectionSlot {
 public:
  explicit ConnectionSlot(Counters& counters) : counters_(&counters) { ++counters_->connections; }
  ~ConnectionSlot() {
    if (counters_) --counters_->connections;
  }
  ConnectionSlot(ConnectionSlot&& other) noexcept : counters_(std::exchange(other.counters_, {})) {}
  ConnectionSlot(const ConnectionSlot&) = delete;
  ConnectionSlot& operator=(const ConnectionSlot&) = delete;
  ConnectionSlot& operator=(ConnectionSlot&&) = delete;

 private:
  Counters* counters_;
};

constexpr std::string_view kRefusal =
    R"({"type":"error","message":"the monitor is read-only: it takes no messages"})";

}  // namespace

std::optional<std::string_view> safePath(std::string_view target) {
  const std::string_view path = target.substr(0, target.find('?'));
  if (path.empty() || path.front() != '/') return std::nullopt;
  if (path.find_first_of(std::string_view("%\\\0", 3)) != std::string_view::npos) {
    return std::nullopt;
  }
  std::size_t start = 1;
  while (start <= path.size()) {
    std::size_t end = path.find('/', start);
    if (end == std::string_view::npos) end = path.size();
    const std::string_view segment = path.substr(start, end - start);
    if (segment == ".." || segment == ".") return std::nullopt;
    start = end + 1;
  }
  return path;
}

class WebServer::Impl {
 public:
  Impl(WebServerOptions options, std::vector<StaticFile> files, ApiHandler api, Welcome welcome)
      : options_(std::move(options)),
        files_(std::move(files)),
        api_(std::move(api)),
        welcome_(std::move(welcome)) {
    ioc_.emplace(1);
    acceptor_.emplace(*ioc_);
    beast::error_code ec;
    const net::ip::address address = net::ip::make_address(options_.bind, ec);
    if (ec) throw std::runtime_error(fmt::format("'{}' is not an IP address", options_.bind));
    const Tcp::endpoint endpoint(address, options_.port);
    acceptor_->open(endpoint.protocol(), ec);
    if (!ec) acceptor_->set_option(net::socket_base::reuse_address(true), ec);
    if (!ec) acceptor_->bind(endpoint, ec);
    if (!ec) acceptor_->listen(net::socket_base::max_listen_connections, ec);
    if (ec) {
      throw std::runtime_error(
          fmt::format("cannot listen on {}:{}: {}", options_.bind, options_.port, ec.message()));
    }
    port_ = acceptor_->local_endpoint().port();
    accept();
    thread_ = std::thread([this] { ioc_->run(); });
  }

  ~Impl() {
    net::post(*ioc_, [this] {
      beast::error_code ignored;
      acceptor_->close(ignored);
      clients_.clear();
    });
    ioc_->stop();
    thread_.join();
    clients_.clear();
    acceptor_.reset();
    // Destroys the handlers still queued, and with them the sessions they hold, while the
    // counters those sessions update still exist.
    ioc_.reset();
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  class HttpSession;
  class WsSession;

  std::uint16_t port() const { return port_; }
  Counters& counters() { return counters_; }
  const WebServerOptions& options() const { return options_; }

  void broadcast(std::string frame) {
    auto shared = std::make_shared<const std::string>(std::move(frame));
    net::post(*ioc_, [this, shared] { deliver(shared); });
  }

  void log(const std::string& line) const {
    if (options_.log) options_.log(line);
  }

  /// The static file or API reply for `target`.
  HttpReply answer(std::string_view target) {
    ++counters_.http_requests;
    const std::optional<std::string_view> path = safePath(target);
    if (path) {
      for (const StaticFile& f : files_) {
        if (f.path == *path) return {200, std::string(f.content_type), std::string(f.body)};
      }
      if (path->starts_with("/api/") && api_) {
        const std::size_t q = target.find('?');
        const std::string_view query =
            q == std::string_view::npos ? std::string_view() : target.substr(q + 1);
        if (std::optional<HttpReply> reply = api_(*path, query)) return *reply;
      }
    }
    ++counters_.not_found;
    return {404, "text/plain", "not found\n"};
  }

  std::string welcome() const { return welcome_ ? welcome_() : std::string(); }
  void addClient(std::shared_ptr<WsSession> client) {
    clients_.insert(std::move(client));
    counters_.websocket_clients = clients_.size();
  }
  void removeClient(const std::shared_ptr<WsSession>& client) {
    clients_.erase(client);
    counters_.websocket_clients = clients_.size();
  }

 private:
  void accept();
  void deliver(const std::shared_ptr<const std::string>& frame);

  WebServerOptions options_;
  std::vector<StaticFile> files_;
  ApiHandler api_;
  Welcome welcome_;
  Counters counters_;
  std::optional<net::io_context> ioc_;
  std::optional<Tcp::acceptor> acceptor_;
  std::set<std::shared_ptr<WsSession>> clients_;
  std::uint16_t port_ = 0;
  std::thread thread_;
};

/// One WebSocket client: at most one frame being written and one waiting.
class WebServer::Impl::WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(Impl& server, Tcp::socket socket, ConnectionSlot slot)
      : server_(server), ws_(std::move(socket)), slot_(std::move(slot)) {}

  void start(http::request<http::empty_body> request) {
    websocket::stream_base::timeout timeout{};
    timeout.handshake_timeout = std::chrono::seconds(10);
    // A client that stops reading stops answering pings too, and is closed after this.
    timeout.idle_timeout = std::chrono::seconds(20);
    timeout.keep_alive_pings = true;
    ws_.set_option(timeout);
    ws_.read_message_max(4096);
    ws_.text(true);
    // A frame is one message: a page takes it in one piece, and no fragment header per 4 KiB.
    ws_.auto_fragment(false);
    ws_.async_accept(request, [self = shared_from_this()](beast::error_code ec) {
      if (ec) return;
      self->server_.addClient(self);
      self->accepted_ = true;
      if (std::string first = self->server_.welcome(); !first.empty()) {
        self->offer(std::make_shared<const std::string>(std::move(first)));
      }
      self->read();
    });
  }

  void offer(std::shared_ptr<const std::string> frame) {
    if (!accepted_ || closing_) return;
    if (writing_) {
      if (waiting_) ++server_.counters().frames_dropped;
      waiting_ = std::move(frame);
      return;
    }
    write(std::move(frame));
  }

 private:
  void write(std::shared_ptr<const std::string> frame) {
    writing_ = std::move(frame);
    ws_.async_write(
        net::buffer(*writing_),
        [self = shared_from_this()](beast::error_code ec, std::size_t) { self->written(ec); });
  }

  void written(beast::error_code ec) {
    writing_.reset();
    if (ec) return drop();
    ++server_.counters().frames_sent;
    if (waiting_) return write(std::exchange(waiting_, {}));
    if (closing_) {
      ws_.async_close(websocket::close_code::policy_error,
                      [self = shared_from_this()](beast::error_code) { self->drop(); });
    }
  }

  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t bytes) {
      if (ec) return self->drop();
      self->refuse(bytes);
    });
  }

  /// The client sent a message: the monitor is read-only.
  void refuse(std::size_t bytes) {
    ++server_.counters().refused_writes;
    beast::error_code ignored;
    const auto remote = beast::get_lowest_layer(ws_).socket().remote_endpoint(ignored);
    server_.log(fmt::format("refused a {}-byte WebSocket message from {}:{} (read-only)", bytes,
                            remote.address().to_string(), remote.port()));
    buffer_.consume(buffer_.size());
    auto refusal = std::make_shared<const std::string>(kRefusal);
    if (writing_) {
      waiting_ = std::move(refusal);
      closing_ = true;
    } else {
      closing_ = true;
      write(std::move(refusal));
    }
  }

  void drop() {
    if (dropped_) return;
    dropped_ = true;
    server_.removeClient(shared_from_this());
  }

  Impl& server_;
  websocket::stream<beast::tcp_stream> ws_;
  ConnectionSlot slot_;
  beast::flat_buffer buffer_;
  std::shared_ptr<const std::string> writing_;
  std::shared_ptr<const std::string> waiting_;
  bool accepted_ = false;
  bool closing_ = false;
  bool dropped_ = false;
};

/// One HTTP connection: bounded requests, keep-alive, or the upgrade to a WebSocket.
class WebServer::Impl::HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(Impl& server, Tcp::socket socket, ConnectionSlot slot)
      : server_(server),
        stream_(std::move(socket)),
        slot_(std::move(slot)),
        buffer_(server.options().header_limit + 1024) {}

  void read() {
    parser_.emplace();
    parser_->header_limit(static_cast<std::uint32_t>(server_.options().header_limit));
    stream_.expires_after(std::chrono::milliseconds(server_.options().request_timeout_ms));
    http::async_read(
        stream_, buffer_, *parser_,
        [self = shared_from_this()](beast::error_code ec, std::size_t) { self->received(ec); });
  }

 private:
  void received(beast::error_code ec) {
    if (ec == http::error::end_of_stream || ec == beast::error::timeout ||
        ec == net::error::operation_aborted || ec == net::error::connection_reset ||
        ec == net::error::eof) {
      return close();
    }
    if (ec) {
      ++server_.counters().bad_requests;
      server_.log(fmt::format("bad request: {}", ec.message()));
      return reply({400, "text/plain", "bad request\n"}, false);
    }
    http::request<http::empty_body> request = parser_->release();
    const std::string_view target(request.target().data(), request.target().size());
    if (websocket::is_upgrade(request)) {
      if (safePath(target) != std::string_view("/ws")) {
        ++server_.counters().not_found;
        return reply({404, "text/plain", "not found\n"}, false);
      }
      stream_.expires_never();
      auto ws = std::make_shared<WsSession>(server_, stream_.release_socket(), std::move(slot_));
      ws->start(std::move(request));
      return;
    }
    if (request.method() != http::verb::get && request.method() != http::verb::head) {
      ++server_.counters().bad_requests;
      return reply({405, "text/plain", "the monitor answers GET only\n"}, false);
    }
    HttpReply answer = server_.answer(target);
    if (request.method() == http::verb::head) answer.body.clear();
    reply(std::move(answer), request.keep_alive());
  }

  void reply(HttpReply answer, bool keep_alive) {
    auto response = std::make_shared<http::response<http::string_body>>(
        static_cast<http::status>(answer.status), 11);
    response->set(http::field::server, "canopy-monitor");
    response->set(http::field::content_type, answer.content_type);
    response->set(http::field::cache_control, "no-store");
    response->set("X-Content-Type-Options", "nosniff");
    response->body() = std::move(answer.body);
    response->keep_alive(keep_alive);
    response->prepare_payload();
    stream_.expires_after(std::chrono::milliseconds(server_.options().request_timeout_ms));
    http::async_write(stream_, *response,
                      [self = shared_from_this(), response](beast::error_code ec, std::size_t) {
                        if (ec) return self->close();
                        if (!response->keep_alive()) return self->linger();
                        self->read();
                      });
  }

  /// After the last response: stop sending, then read and drop what the client is still
  /// sending (a huge header) for a while, so that closing does not reset the connection and
  /// discard the response before the client read it. Bounded in bytes and time.
  void linger() {
    beast::error_code ignored;
    stream_.socket().shutdown(Tcp::socket::shutdown_send, ignored);
    stream_.expires_after(std::chrono::seconds(2));
    drain();
  }
  void drain() {
    stream_.async_read_some(net::buffer(scratch_),
                            [self = shared_from_this()](beast::error_code ec, std::size_t n) {
                              self->drained_ += n;
                              if (ec || self->drained_ > kMaxDrained) return self->close();
                              self->drain();
                            });
  }

  void close() {
    beast::error_code ignored;
    stream_.socket().shutdown(Tcp::socket::shutdown_send, ignored);
    stream_.close();
  }

  static constexpr std::size_t kMaxDrained = 4 << 20;
  std::array<char, 4096> scratch_{};
  std::size_t drained_ = 0;

  Impl& server_;
  beast::tcp_stream stream_;
  ConnectionSlot slot_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::empty_body>> parser_;
};

void WebServer::Impl::accept() {
  acceptor_->async_accept(*ioc_, [this](beast::error_code ec, Tcp::socket s) {
    if (ec == net::error::operation_aborted) return;
    if (!ec) {
      if (counters_.connections >= options_.max_connections) {
        log("refused a connection: too many open");
        beast::error_code ignored;
        s.close(ignored);
      } else {
        std::make_shared<HttpSession>(*this, std::move(s), ConnectionSlot(counters_))->read();
      }
    }
    accept();
  });
}

void WebServer::Impl::deliver(const std::shared_ptr<const std::string>& frame) {
  for (const std::shared_ptr<WsSession>& client : clients_) client->offer(frame);
}

WebServer::WebServer(WebServerOptions options, std::vector<StaticFile> files, ApiHandler api,
                     Welcome welcome)
    : impl_(std::make_shared<Impl>(std::move(options), std::move(files), std::move(api),
                                   std::move(welcome))) {}

WebServer::~WebServer() = default;

std::uint16_t WebServer::port() const {
  return impl_->port();
}

void WebServer::broadcast(std::string frame) {
  impl_->broadcast(std::move(frame));
}

WebServerStats WebServer::stats() const {
  const Counters& c = impl_->counters();
  WebServerStats s;
  s.http_requests = c.http_requests;
  s.bad_requests = c.bad_requests;
  s.not_found = c.not_found;
  s.frames_sent = c.frames_sent;
  s.frames_dropped = c.frames_dropped;
  s.refused_writes = c.refused_writes;
  s.websocket_clients = c.websocket_clients;
  s.connections = c.connections;
  return s;
}

}  // namespace canopy::monitor
