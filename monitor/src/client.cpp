// A small blocking HTTP and WebSocket client of the monitor's server on Boost.Beast (client.h,
// through the adapter beast.h): the tests' and benchmarks' side of the connection.
#include <bisector/monitor/client.h>

#include <bisector/monitor/protocol.h>
#include <bisector/result.h>

#include "beast.h"

#include <chrono>
#include <map>
#include <string>


namespace bisector::monitor {

namespace {
HttpReply http_request(http::verb verb, const std::string& host, uint16_t port, const std::string& target,
                       const std::string& body, const std::map<std::string, std::string>& headers) {
  net::io_context io;
  beast::tcp_stream stream(io);
  beast::error_code ec;
  stream.connect(tcp::endpoint(net::ip::make_address(host), port), ec);
  if (ec) throw BisectorError("monitor client: cannot connect to " + host + ":" + std::to_string(port) + ": " + ec.message());
  http::request<http::string_body> req{verb, target, 11};
  req.set(http::field::host, host + ":" + std::to_string(port));
  for (const auto& [k, v] : headers) req.set(k, v);
  if (verb == http::verb::post) {
    req.body() = body;
    req.prepare_payload();
  }
  http::write(stream, req, ec);
  beast::flat_buffer buf;
  http::response<http::string_body> res;
  if (!ec) http::read(stream, buf, res, ec);
  if (ec && ec != http::error::end_of_stream) throw BisectorError("monitor client: " + ec.message());
  HttpReply r;
  r.status = static_cast<int>(res.result_int());
  r.body = res.body();
  for (const auto& f : res) {
    std::string name(f.name_string());
    for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    r.headers[name] = std::string(f.value());
  }
  return r;
}
}  // namespace

HttpReply http_get(const std::string& host, uint16_t port, const std::string& target,
                   const std::map<std::string, std::string>& headers) {
  return http_request(http::verb::get, host, port, target, {}, headers);
}

HttpReply http_post(const std::string& host, uint16_t port, const std::string& target, const std::string& body,
                    const std::map<std::string, std::string>& headers) {
  return http_request(http::verb::post, host, port, target, body, headers);
}

struct Client::Impl {
  net::io_context io;
  ws::stream<beast::tcp_stream> ws{io};
  beast::flat_buffer buf;
  bool closed = false;
  bool pending = false;
  std::optional<Client::Message> ready;
};

Client::Client(const ClientOptions& o) : impl_(std::make_unique<Impl>()) {
  beast::error_code ec;
  beast::get_lowest_layer(impl_->ws).connect(tcp::endpoint(net::ip::make_address(o.host), o.port), ec);
  if (ec) throw BisectorError("monitor client: cannot connect: " + ec.message());
  impl_->ws.set_option(ws::stream_base::decorator([h = o.headers](ws::request_type& req) {
    for (const auto& [k, v] : h) req.set(k, v);
  }));
  ws::response_type res;
  impl_->ws.handshake(res, o.host + ":" + std::to_string(o.port), o.target, ec);
  if (ec) throw BisectorError("monitor client: upgrade refused: " + ec.message());
  impl_->ws.read_message_max(kMaxBinaryBytes);
}

Client::~Client() {
  if (impl_->closed) return;
  beast::error_code ec;
  beast::get_lowest_layer(impl_->ws).socket().close(ec);
}

std::optional<Client::Message> Client::read(double timeout_s) {
  Impl& m = *impl_;
  if (m.closed) return std::nullopt;
  if (!m.pending) {
    m.pending = true;
    m.ws.async_read(m.buf, [&m](beast::error_code ec, size_t) {
      m.pending = false;
      if (ec) {
        m.closed = true;
        return;
      }
      m.ready = Message{beast::buffers_to_string(m.buf.data()), m.ws.got_binary()};
      m.buf.consume(m.buf.size());
    });
  }
  // A read still pending after the timeout stays pending for the next call.
  m.io.restart();
  m.io.run_for(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(timeout_s)));
  std::optional<Message> out = std::move(m.ready);
  m.ready.reset();
  return out;
}

void Client::send_text(const std::string& s) {
  beast::error_code ec;
  impl_->ws.text(true);
  impl_->ws.write(net::buffer(s), ec);
  if (ec) impl_->closed = true;
}

bool Client::closed() const { return impl_->closed; }
int Client::close_code() const { return static_cast<int>(impl_->ws.reason().code); }
std::string Client::close_reason() const { return std::string(impl_->ws.reason().reason.c_str()); }

}  // namespace bisector::monitor
