// The monitor's server on Boost.Beast (through the adapter beast.h).
#include <bisector/monitor/server.h>

#include <bisector/data_dir.h>

#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>

#include "beast.h"
#include <spdlog/spdlog.h>

#include <atomic>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>

namespace bisector::monitor {
namespace {

namespace fs = std::filesystem;

constexpr size_t kMaxRequestBody = 64u << 10;
constexpr size_t kMaxTransportBytes = 64u << 10;

bool equal_constant_time(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned char d = 0;
  for (size_t i = 0; i < a.size(); ++i) d |= static_cast<unsigned char>(a[i] ^ b[i]);
  return d == 0;
}

std::string mime_type(const fs::path& p) {
  const std::string e = p.extension().string();
  if (e == ".html") return "text/html; charset=utf-8";
  if (e == ".js" || e == ".mjs") return "text/javascript; charset=utf-8";
  if (e == ".css") return "text/css; charset=utf-8";
  if (e == ".json" || e == ".map") return "application/json";
  if (e == ".png") return "image/png";
  if (e == ".svg") return "image/svg+xml";
  return "application/octet-stream";
}

/// The value of `key` in a query string or a Cookie header ("a=1&b=2" / "a=1; b=2").
std::string find_param(std::string_view s, std::string_view key, char sep) {
  size_t pos = 0;
  while (pos <= s.size()) {
    size_t end = s.find(sep, pos);
    if (end == std::string_view::npos) end = s.size();
    std::string_view kv = s.substr(pos, end - pos);
    while (!kv.empty() && kv.front() == ' ') kv.remove_prefix(1);
    if (kv.size() > key.size() && kv.substr(0, key.size()) == key && kv[key.size()] == '=')
      return std::string(kv.substr(key.size() + 1));
    pos = end + 1;
  }
  return {};
}

}  // namespace

Outgoing text_message(std::string s) { return {std::make_shared<const std::string>(std::move(s)), false}; }
Outgoing binary_message(std::string s) { return {std::make_shared<const std::string>(std::move(s)), true}; }

bool is_loopback(const std::string& address) {
  if (address == "localhost") return true;
  boost::system::error_code ec;
  const auto a = net::ip::make_address(address, ec);
  return !ec && a.is_loopback();
}

std::string generate_token() {
  std::random_device rd;
  static constexpr char hex[] = "0123456789abcdef";
  std::string t;
  for (int i = 0; i < 32; ++i) {
    const unsigned v = rd() & 0xff;
    t += hex[v >> 4];
    t += hex[v & 15];
  }
  return t;
}

std::string find_web_dir() {
  auto ok = [](const fs::path& d) { return !d.empty() && fs::exists(d / "index.html"); };
  if (const char* e = std::getenv("BISECTOR_WEB_DIR"); e && ok(e)) return e;
  const DataDir d = find_data_dir();
  if (d.origin == "installed" && ok(fs::path(d.path) / "web")) return (fs::path(d.path) / "web").string();
#ifdef BISECTOR_WEB_BUILD_DIR
  // Only a binary inside the build tree it was built in reads the build's assets.
  const std::string self = self_binary_path();
  const std::string build = BISECTOR_BUILD_DIR;
  if (self.rfind(build + "/", 0) == 0 && ok(BISECTOR_WEB_BUILD_DIR)) return BISECTOR_WEB_BUILD_DIR;
#endif
  return {};
}

class WsSession;

struct Server::Impl {
  ServerOptions opts;
  net::io_context io{1};
  tcp::acceptor acceptor{io};
  net::steady_timer status_timer{io};
  std::thread thread;
  uint16_t port = 0;
  std::string host;  // as the URL names it
  mutable std::mutex mu;
  std::vector<std::weak_ptr<WsSession>> sessions;
  std::atomic<uint64_t> connections{0}, sent{0}, dropped{0}, rejected{0};
  std::atomic<bool> stopped{false};

  void accept();
  void tick_status();
  std::vector<std::shared_ptr<WsSession>> live_sessions();
  void reject(const std::string& why, const std::string& peer) {
    ++rejected;
    spdlog::warn("monitor: refused {}: {}", peer, why);
  }
  /// Token and Host checks of any request; empty when it passes, else the reason.
  std::string check_request(const http::request<http::string_body>& req) const;
};

/// One WebSocket client: a bounded queue written in order, a read loop for the page's commands.
class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket s, Server::Impl* srv, std::string peer)
      : ws_(std::move(s)), srv_(srv), peer_(std::move(peer)) {}

  void start(http::request<http::string_body> req) {
    // Beast's own limit only bounds memory; the schema's smaller one is checked on a whole
    // message, so that the page is told why (1009) before the connection ends.
    ws_.read_message_max(kMaxTransportBytes);
    ws_.set_option(ws::stream_base::timeout::suggested(beast::role_type::server));
    ws_.async_accept(req, [self = shared_from_this()](beast::error_code ec) {
      if (ec) return;
      ++self->srv_->connections;
      spdlog::info("monitor: client {} connected", self->peer_);
      if (self->srv_->opts.on_connect)
        for (auto& m : self->srv_->opts.on_connect()) self->enqueue(m, true);
      self->read();
    });
  }

  /// From any thread. `keep`: never dropped (the hello, the mesh, replies).
  void enqueue(const Outgoing& m, bool keep = false) {
    bool kick = false;
    {
      std::lock_guard lock(mu_);
      if (closing_) return;
      queue_.push_back({m, keep});
      bytes_ += m.data->size();
      while ((queue_.size() > srv_->opts.queue_messages || bytes_ > srv_->opts.queue_bytes) && drop_one()) {}
      if (!writing_) kick = writing_ = true;
    }
    if (kick) net::post(ws_.get_executor(), [self = shared_from_this()] { self->write_next(); });
  }

  /// Periodic: tells the client how many frames it lost (when that changed).
  void report_status() {
    uint64_t d;
    {
      std::lock_guard lock(mu_);
      if (dropped_ == reported_) return;
      d = reported_ = dropped_;
    }
    enqueue(text_message("{\"type\":\"client\",\"dropped\":" + std::to_string(d) + "}"), true);
  }

  void close(ws::close_code code, const std::string& reason) {
    {
      std::lock_guard lock(mu_);
      if (closing_) return;
      closing_ = true;
      queue_.clear();
    }
    spdlog::warn("monitor: closing client {}: {}", peer_, reason);
    ws::close_reason cr(code, reason.substr(0, 120));
    ws_.async_close(cr, [self = shared_from_this()](beast::error_code) {});
  }

 private:
  struct Item {
    Outgoing m;
    bool keep;
  };
  // Under mu_: drops the oldest droppable binary frame, else the oldest droppable message.
  bool drop_one() {
    auto victim = queue_.end();
    for (auto it = queue_.begin(); it != queue_.end(); ++it) {
      if (it->keep) continue;
      if (it->m.binary) {
        victim = it;
        break;
      }
      if (victim == queue_.end()) victim = it;
    }
    if (victim == queue_.end()) return false;
    bytes_ -= victim->m.data->size();
    queue_.erase(victim);
    ++dropped_;
    ++srv_->dropped;
    return true;
  }

  void write_next() {
    {
      std::lock_guard lock(mu_);
      if (closing_ || queue_.empty()) {
        writing_ = false;
        return;
      }
      current_ = std::move(queue_.front().m);
      bytes_ -= current_.data->size();
      queue_.pop_front();
    }
    ws_.binary(current_.binary);
    ws_.async_write(net::buffer(*current_.data), [self = shared_from_this()](beast::error_code ec, size_t) {
      if (ec) {
        std::lock_guard lock(self->mu_);
        self->writing_ = false;
        self->closing_ = true;
        self->queue_.clear();
        return;
      }
      ++self->srv_->sent;
      self->write_next();
    });
  }

  void read() {
    ws_.async_read(buf_, [self = shared_from_this()](beast::error_code ec, size_t) {
      if (ec == ws::error::message_too_big) {
        ++self->srv_->rejected;
        return self->close(ws::close_code::too_big, "message larger than " + std::to_string(kMaxClientMessageBytes) + " bytes");
      }
      if (ec) {
        if (ec != ws::error::closed) spdlog::info("monitor: client {} gone: {}", self->peer_, ec.message());
        std::lock_guard lock(self->mu_);
        self->closing_ = true;
        self->queue_.clear();
        return;
      }
      if (self->ws_.got_binary()) {
        ++self->srv_->rejected;
        return self->close(ws::close_code::policy_error, "binary messages from the page are not accepted");
      }
      const std::string text = beast::buffers_to_string(self->buf_.data());
      self->buf_.consume(self->buf_.size());
      if (text.size() > kMaxClientMessageBytes) {
        ++self->srv_->rejected;
        return self->close(ws::close_code::too_big, "message of " + std::to_string(text.size()) + " bytes, larger than " +
                                                        std::to_string(kMaxClientMessageBytes));
      }
      auto msg = parse_client_message(text);
      if (!msg) {
        ++self->srv_->rejected;
        return self->close(ws::close_code::policy_error, msg.error().to_string());
      }
      if (self->srv_->opts.on_message)
        for (auto& r : self->srv_->opts.on_message(*msg)) self->enqueue(r, true);
      self->read();
    });
  }

  ws::stream<beast::tcp_stream> ws_;
  Server::Impl* srv_;
  std::string peer_;
  beast::flat_buffer buf_;
  std::mutex mu_;
  std::deque<Item> queue_;
  size_t bytes_ = 0;
  bool writing_ = false, closing_ = false;
  Outgoing current_;
  uint64_t dropped_ = 0, reported_ = 0;
};

/// One HTTP connection: requests until it closes or upgrades to a WebSocket.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket s, Server::Impl* srv)
      : stream_(std::move(s)), srv_(srv) {
    beast::error_code ec;
    const auto ep = stream_.socket().remote_endpoint(ec);
    peer_ = ec ? "?" : ep.address().to_string() + ":" + std::to_string(ep.port());
  }
  void run() { read(); }

 private:
  void read() {
    parser_.emplace();
    parser_->body_limit(kMaxRequestBody);
    parser_->header_limit(16u << 10);
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buf_, *parser_, [self = shared_from_this()](beast::error_code ec, size_t) {
      if (ec == http::error::end_of_stream) {
        beast::error_code ignored;
        self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
        return;
      }
      if (ec) {
        if (ec == http::error::body_limit || ec == http::error::header_limit) {
          self->srv_->reject("request too large", self->peer_);
          self->send(self->plain(http::status::payload_too_large, "request too large\n", 11, false));
        }
        return;
      }
      self->handle(self->parser_->release());
    });
  }

  http::response<http::string_body> plain(http::status st, std::string body, unsigned version, bool keep_alive) {
    http::response<http::string_body> res{st, version};
    res.set(http::field::content_type, "text/plain; charset=utf-8");
    res.set(http::field::cache_control, "no-store");
    res.keep_alive(keep_alive);
    res.body() = std::move(body);
    res.prepare_payload();
    return res;
  }

  void handle(http::request<http::string_body> req) {
    const std::string why = srv_->check_request(req);
    const bool upgrade = ws::is_upgrade(req);
    if (!why.empty()) {
      srv_->reject(why, peer_);
      return send(plain(why.rfind("token", 0) == 0 ? http::status::unauthorized : http::status::forbidden, why + "\n",
                        req.version(), false));
    }
    std::string target(req.target());
    const std::string path = target.substr(0, target.find('?'));
    if (upgrade) {
      if (path != "/ws") return send(plain(http::status::not_found, "no WebSocket here\n", req.version(), false));
      // A page from elsewhere must not drive this one: its Origin must be this server.
      const auto origin = req.find(http::field::origin);
      if (origin != req.end()) {
        const std::string want = "http://" + std::string(req[http::field::host]);
        if (origin->value() != want) {
          srv_->reject("WebSocket Origin " + std::string(origin->value()) + " is not " + want, peer_);
          return send(plain(http::status::forbidden, "foreign Origin\n", req.version(), false));
        }
      }
      auto s = std::make_shared<WsSession>(stream_.release_socket(), srv_, peer_);
      {
        std::lock_guard lock(srv_->mu);
        std::erase_if(srv_->sessions, [](const auto& w) { return w.expired(); });
        srv_->sessions.push_back(s);
      }
      s->start(std::move(req));
      return;
    }
    if (path.rfind("/api/", 0) == 0) {
      if (!srv_->opts.api) return send(plain(http::status::not_found, "no API in this mode\n", req.version(), req.keep_alive()));
      if (req.method() != http::verb::get && req.method() != http::verb::post)
        return send(plain(http::status::method_not_allowed, "GET or POST\n", req.version(), false));
      if (req.method() == http::verb::post) {
        // Another site's page can POST a form here, but not with this type (that needs a CORS
        // preflight, never answered) and not with this server's Origin.
        const std::string type(req[http::field::content_type]);
        const auto origin = req.find(http::field::origin);
        if (type.rfind("application/json", 0) != 0 ||
            (origin != req.end() && origin->value() != "http://" + std::string(req[http::field::host]))) {
          srv_->reject("POST " + path + " without JSON or from a foreign Origin", peer_);
          return send(plain(http::status::forbidden, "POST needs Content-Type: application/json from this page\n", req.version(), false));
        }
      }
      ApiResponse r;
      try {
        r = srv_->opts.api(ApiRequest{std::string(req.method_string()), target, req.body()});
      } catch (const std::exception& e) {
        r = {500, std::string("{\"error\":") + "\"internal error\"}", "application/json"};
        spdlog::error("monitor: {} {}: {}", std::string(req.method_string()), path, e.what());
      }
      http::response<http::string_body> res{static_cast<http::status>(r.status), req.version()};
      res.set(http::field::content_type, r.content_type);
      res.set(http::field::cache_control, "no-store");
      res.keep_alive(req.keep_alive());
      res.body() = std::move(r.body);
      res.prepare_payload();
      return send(std::move(res));
    }
    if (req.method() != http::verb::get && req.method() != http::verb::head)
      return send(plain(http::status::method_not_allowed, "GET only\n", req.version(), false));
    // Static assets: a name under web_dir, no "..", no hidden files.
    std::string rel = path == "/" ? "index.html" : path.substr(1);
    if (rel.find("..") != std::string::npos || rel.find('\\') != std::string::npos || rel.find("/.") != std::string::npos ||
        rel.empty() || rel[0] == '.')
      return send(plain(http::status::not_found, "not found\n", req.version(), req.keep_alive()));
    const fs::path file = fs::path(srv_->opts.web_dir) / rel;
    std::ifstream in(file, std::ios::binary);
    if (!in || !fs::is_regular_file(file)) return send(plain(http::status::not_found, "not found\n", req.version(), req.keep_alive()));
    std::ostringstream ss;
    ss << in.rdbuf();
    http::response<http::string_body> res{http::status::ok, req.version()};
    res.set(http::field::content_type, mime_type(file));
    res.set(http::field::cache_control, "no-store");
    res.set("X-Content-Type-Options", "nosniff");
    res.set("Content-Security-Policy",
            "default-src 'self'; connect-src 'self' ws: ; img-src 'self' data: blob:; style-src 'self' 'unsafe-inline'");
    // The page is opened once with ?token=...; the cookie carries it to the assets and /ws.
    if (!srv_->opts.token.empty())
      res.set(http::field::set_cookie, "bisector_token=" + srv_->opts.token + "; Path=/; HttpOnly; SameSite=Strict");
    res.keep_alive(req.keep_alive());
    if (req.method() == http::verb::get) res.body() = ss.str();
    res.prepare_payload();
    if (req.method() == http::verb::head) res.content_length(ss.str().size());
    send(std::move(res));
  }

  void send(http::response<http::string_body> res) {
    auto sp = std::make_shared<http::response<http::string_body>>(std::move(res));
    http::async_write(stream_, *sp, [self = shared_from_this(), sp](beast::error_code ec, size_t) {
      if (ec) return;
      if (!sp->keep_alive()) {
        beast::error_code ignored;
        self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
        return;
      }
      self->read();
    });
  }

  beast::tcp_stream stream_;
  Server::Impl* srv_;
  std::string peer_;
  beast::flat_buffer buf_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

std::string Server::Impl::check_request(const http::request<http::string_body>& req) const {
  // Host: a name of this server (a page of another site reached through DNS rebinding names
  // its own host).
  const std::string h(req[http::field::host]);
  const std::string p = ":" + std::to_string(port);
  const bool host_ok = h == host + p || h == "127.0.0.1" + p || h == "localhost" + p || h == "[::1]" + p ||
                       (!is_loopback(opts.address) && !opts.token.empty());
  if (!host_ok) return "Host header '" + h.substr(0, 80) + "' is not this server";
  if (opts.token.empty()) return {};
  const std::string target(req.target());
  const auto q = target.find('?');
  std::string given = q == std::string::npos ? std::string() : find_param(std::string_view(target).substr(q + 1), "token", '&');
  if (given.empty()) given = find_param(std::string(req[http::field::cookie]), "bisector_token", ';');
  if (given.empty()) {
    const std::string auth(req[http::field::authorization]);
    if (auth.rfind("Bearer ", 0) == 0) given = auth.substr(7);
  }
  if (given.empty()) return "token missing";
  if (!equal_constant_time(given, opts.token)) return "token wrong";
  return {};
}

std::vector<std::shared_ptr<WsSession>> Server::Impl::live_sessions() {
  std::vector<std::shared_ptr<WsSession>> live;
  std::lock_guard lock(mu);
  for (auto& w : sessions)
    if (auto s = w.lock()) live.push_back(std::move(s));
  return live;
}

void Server::Impl::accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket s) {
    if (ec) return;  // closed
    std::make_shared<HttpSession>(std::move(s), this)->run();
    accept();
  });
}

void Server::Impl::tick_status() {
  status_timer.expires_after(std::chrono::seconds(1));
  status_timer.async_wait([this](beast::error_code ec) {
    if (ec) return;
    for (auto& s : live_sessions()) s->report_status();
    tick_status();
  });
}

Server::Server(ServerOptions opts) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.opts = std::move(opts);
  if (!is_loopback(m.opts.address) && m.opts.token.empty())
    throw BisectorError("monitor: binding " + m.opts.address + " (not loopback) needs a token");
  if (m.opts.web_dir.empty() || !fs::exists(fs::path(m.opts.web_dir) / "index.html"))
    throw BisectorError("monitor: no page assets (index.html) in '" + m.opts.web_dir +
                        "' (build the web/ target, or set BISECTOR_WEB_DIR)");
  boost::system::error_code ec;
  const std::string addr = m.opts.address == "localhost" ? "127.0.0.1" : m.opts.address;
  const auto a = net::ip::make_address(addr, ec);
  if (ec) throw BisectorError("monitor: '" + m.opts.address + "' is not an IP address");
  const tcp::endpoint ep(a, m.opts.port);
  m.acceptor.open(ep.protocol(), ec);
  if (!ec) m.acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) m.acceptor.bind(ep, ec);
  if (!ec) m.acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) throw BisectorError("monitor: cannot listen on " + addr + ":" + std::to_string(m.opts.port) + ": " + ec.message());
  m.port = m.acceptor.local_endpoint().port();
  m.host = a.is_v6() ? "[" + addr + "]" : addr;
  m.accept();
  m.tick_status();
  m.thread = std::thread([&m] { m.io.run(); });
}

Server::~Server() { stop(); }

void Server::stop() {
  Impl& m = *impl_;
  if (m.stopped.exchange(true)) return;
  net::post(m.io, [&m] {
    beast::error_code ec;
    m.acceptor.close(ec);
    m.status_timer.cancel();
    for (auto& s : m.live_sessions()) s->close(ws::close_code::going_away, "server stopping");
  });
  // Let the close handshakes go out, then stop whatever is still pending.
  auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
  while (std::chrono::steady_clock::now() < deadline && clients() > 0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  m.io.stop();
  if (m.thread.joinable()) m.thread.join();
}

uint16_t Server::port() const { return impl_->port; }

std::string Server::url() const {
  std::string u = "http://" + impl_->host + ":" + std::to_string(impl_->port) + "/";
  if (!impl_->opts.token.empty()) u += "?token=" + impl_->opts.token;
  return u;
}

void Server::publish(const Outgoing& m) {
  for (auto& s : impl_->live_sessions()) s->enqueue(m);
}

size_t Server::clients() const {
  std::lock_guard lock(impl_->mu);
  size_t n = 0;
  for (auto& w : impl_->sessions) n += !w.expired();
  return n;
}

ServerStats Server::stats() const {
  ServerStats s;
  s.clients = clients();
  s.connections = impl_->connections;
  s.sent = impl_->sent;
  s.dropped = impl_->dropped;
  s.rejected = impl_->rejected;
  return s;
}

}  // namespace bisector::monitor
