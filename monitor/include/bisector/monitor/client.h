// A WebSocket and HTTP client of the monitor's server, for the tests and bench_live (a real
// socket: what a page does, without a browser). Implemented in server.cpp, the Beast file.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>

namespace bisector::monitor {

struct HttpReply {
  int status = 0;
  std::string body;
  std::map<std::string, std::string> headers;  ///< lower-case names
};
/// GET `target` from HOST:PORT with the given extra headers (Host is set unless given).
/// Throws BisectorError if it cannot connect.
HttpReply http_get(const std::string& host, uint16_t port, const std::string& target,
                   const std::map<std::string, std::string>& headers = {});

/// POST `body` to `target` (headers as for http_get; no Content-Type unless given).
HttpReply http_post(const std::string& host, uint16_t port, const std::string& target, const std::string& body,
                    const std::map<std::string, std::string>& headers = {});

struct ClientOptions {
  std::string host = "127.0.0.1";
  uint16_t port = 0;
  std::string target = "/ws";
  std::map<std::string, std::string> headers;  ///< e.g. Origin, Cookie
};

class Client {
 public:
  /// Connects and upgrades; throws BisectorError (with the HTTP status, e.g. "403") if refused.
  explicit Client(const ClientOptions& o);
  ~Client();
  struct Message {
    std::string data;
    bool binary = false;
  };
  /// The next message, or nullopt if none came within `timeout_s` or the server closed.
  std::optional<Message> read(double timeout_s);
  void send_text(const std::string& s);
  bool closed() const;
  /// The server's close code and reason, once closed (0 and empty before).
  int close_code() const;
  std::string close_reason() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bisector::monitor
