// The monitor's HTTP and WebSocket server (Boost.Beast, on one io_context thread of its own):
// the page's static assets at /, the message stream at /ws, and the page's few commands.
// publish() never blocks on a client: each client has a bounded queue, and a slow client
// loses its oldest frames (counted, and told to it) instead of holding up the caller.
#pragma once

#include <bisector/monitor/protocol.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace bisector::monitor {

/// One message to a client: JSON text or a binary frame.
struct Outgoing {
  std::shared_ptr<const std::string> data;
  bool binary = false;
};
Outgoing text_message(std::string s);
Outgoing binary_message(std::string s);

/// A request to the page's API (/api/...), after the token and Host checks.
struct ApiRequest {
  std::string method;  ///< "GET" or "POST"
  std::string target;  ///< path and query, e.g. "/api/frame?t=1.5"
  std::string body;    ///< JSON for POST (at most 64 KiB)
};
struct ApiResponse {
  int status = 200;
  std::string body;
  std::string content_type = "application/json";
};

struct ServerOptions {
  std::string address = "127.0.0.1";
  uint16_t port = 0;            ///< 0: any free port (port() tells which)
  /// Checked on every request and upgrade when set. Required for a non-loopback address.
  std::string token;
  std::string web_dir;          ///< the page's assets (index.html, app.js, ...)
  size_t queue_messages = 512;  ///< per client; past it the oldest frames are dropped
  size_t queue_bytes = 32u << 20;
  /// What a new client gets first (the hello, the object mesh), in order. Called on the
  /// server's thread.
  std::function<std::vector<Outgoing>()> on_connect;
  /// A valid message from a page (on the server's thread); returns the replies to that page.
  std::function<std::vector<Outgoing>(const ClientMessage&)> on_message;
  /// /api/... requests (viewer and review); null: 404. On the server's thread.
  std::function<ApiResponse(const ApiRequest&)> api;
};

struct ServerStats {
  size_t clients = 0;
  uint64_t connections = 0;      ///< accepted WebSocket clients, ever
  uint64_t sent = 0;             ///< messages written to clients
  uint64_t dropped = 0;          ///< messages a slow client lost
  uint64_t rejected = 0;         ///< requests refused (token, Host, Origin, size, schema)
};

/// True for 127.0.0.0/8, ::1 and "localhost".
bool is_loopback(const std::string& address);
/// 32 random bytes as 64 hex digits (std::random_device).
std::string generate_token();

class Server {
 public:
  /// Binds and listens, then serves on a thread of its own. Throws BisectorError if the
  /// address is not loopback and no token is set, if it cannot bind, or if web_dir has no
  /// index.html.
  explicit Server(ServerOptions opts);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;
  uint16_t port() const;
  /// http://HOST:PORT/ (with ?token=... when a token is set: the URL to open).
  std::string url() const;
  /// To every connected client; never waits for one. Thread-safe.
  void publish(const Outgoing& m);
  size_t clients() const;
  ServerStats stats() const;
  /// Closes every connection and joins the thread (the destructor does it too).
  void stop();
  struct Impl;  ///< server.cpp's (its sessions reach it)

 private:
  std::unique_ptr<Impl> impl_;
};

/// Where the page's assets are: $BISECTOR_WEB_DIR, else the installed share/bisector/web
/// beside the binary, else (build tree only) the build's web/dist. Empty if none has index.html.
std::string find_web_dir();

}  // namespace bisector::monitor
