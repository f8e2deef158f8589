// The monitor's server on real sockets: assets, token, Host and Origin checks, the page's
// messages, and bounded per-client queues that never block the publisher.
#include <bisector/monitor/client.h>
#include <bisector/monitor/server.h>
#include <bisector/monitor/setup.h>

#include <catch2/catch.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::monitor;
namespace fs = std::filesystem;

namespace {

std::string web_dir() {
  const fs::path d = fs::path(BISECTOR_TEST_TMP) / "monitor-web";
  fs::create_directories(d);
  std::ofstream(d / "index.html") << "<!doctype html><title>t</title>";
  std::ofstream(d / "app.js") << "console.log(1)";
  return d.string();
}

ServerOptions options() {
  ServerOptions o;
  o.web_dir = web_dir();
  o.on_connect = [] { return std::vector<Outgoing>{text_message(R"({"type":"hello"})")}; };
  o.on_message = [](const ClientMessage& m) -> std::vector<Outgoing> {
    if (const auto* p = std::get_if<Ping>(&m)) return {text_message("pong " + std::to_string(p->id))};
    return {};
  };
  return o;
}

std::string host_of(const Server& s) { return "127.0.0.1:" + std::to_string(s.port()); }

/// The status of a WebSocket upgrade request to /ws with these extra headers.
int upgrade_status(const Server& s, std::map<std::string, std::string> h) {
  h["Connection"] = "Upgrade";
  h["Upgrade"] = "websocket";
  h["Sec-WebSocket-Version"] = "13";
  h["Sec-WebSocket-Key"] = "dGhlIHNhbXBsZSBub25jZQ==";
  return http_get("127.0.0.1", s.port(), "/ws", h).status;
}

}  // namespace

TEST_CASE("the listen option") {
  auto a = parse_listen("8080");
  REQUIRE(a.ok());
  CHECK(a->address == "127.0.0.1");
  CHECK(a->port == 8080);
  auto b = parse_listen("[::1]:0");
  REQUIRE(b.ok());
  CHECK(b->address == "::1");
  CHECK_FALSE(parse_listen("host:99999").ok());
  CHECK_FALSE(parse_listen(":80").ok());
  CHECK_FALSE(parse_listen("80x").ok());
  CHECK(is_loopback("127.0.0.5"));
  CHECK(is_loopback("::1"));
  CHECK_FALSE(is_loopback("0.0.0.0"));
  CHECK_FALSE(is_loopback("192.0.2.1"));
}

TEST_CASE("a non-loopback address without a token is refused") {
  ServerOptions o = options();
  o.address = "0.0.0.0";
  CHECK_THROWS_WITH(Server(o), Catch::Contains("needs a token"));
}

TEST_CASE("the assets are served, nothing outside them") {
  Server s(options());
  auto r = http_get("127.0.0.1", s.port(), "/");
  CHECK(r.status == 200);
  CHECK_THAT(r.body, Catch::Contains("<title>t</title>"));
  CHECK(r.headers["content-type"].rfind("text/html", 0) == 0);
  CHECK(http_get("127.0.0.1", s.port(), "/app.js").status == 200);
  CHECK(http_get("127.0.0.1", s.port(), "/../CMakeLists.txt").status == 404);
  CHECK(http_get("127.0.0.1", s.port(), "/nope.js").status == 404);
  CHECK(http_get("127.0.0.1", s.port(), "/api/session").status == 404);
  // A page of another site reaching us through DNS rebinding names its own host.
  CHECK(http_get("127.0.0.1", s.port(), "/", {{"Host", "evil.example:80"}}).status == 403);
  CHECK(s.stats().rejected >= 1);
}

TEST_CASE("with a token every request and upgrade must carry it") {
  ServerOptions o = options();
  o.token = "0123456789abcdef0123456789abcdef";
  Server s(o);
  CHECK_THAT(s.url(), Catch::EndsWith("/?token=" + o.token));
  CHECK(http_get("127.0.0.1", s.port(), "/").status == 401);
  CHECK(http_get("127.0.0.1", s.port(), "/?token=wrong").status == 401);
  CHECK(http_get("127.0.0.1", s.port(), "/app.js", {{"Cookie", "bisector_token=0123456789abcdef0123456789abcdeX"}}).status == 401);
  auto ok = http_get("127.0.0.1", s.port(), "/?token=" + o.token);
  CHECK(ok.status == 200);
  CHECK_THAT(ok.headers["set-cookie"], Catch::Contains("HttpOnly"));
  CHECK(http_get("127.0.0.1", s.port(), "/app.js", {{"Cookie", "a=b; bisector_token=" + o.token}}).status == 200);
  CHECK(http_get("127.0.0.1", s.port(), "/app.js", {{"Authorization", "Bearer " + o.token}}).status == 200);
  CHECK(upgrade_status(s, {}) == 401);
  CHECK(upgrade_status(s, {{"Cookie", "bisector_token=nope"}}) == 401);
  ClientOptions co;
  co.port = s.port();
  CHECK_THROWS_WITH(Client(co), Catch::Contains("declined"));
  co.headers["Cookie"] = "bisector_token=" + o.token;
  Client c(co);
  auto hello = c.read(5);
  REQUIRE(hello);
  CHECK(hello->data == R"({"type":"hello"})");
}

TEST_CASE("a WebSocket upgrade from a foreign Origin is refused") {
  Server s(options());
  ClientOptions co;
  co.port = s.port();
  co.headers["Origin"] = "http://evil.example";
  CHECK(upgrade_status(s, {{"Origin", "http://evil.example"}}) == 403);
  CHECK(upgrade_status(s, {{"Origin", "http://127.0.0.1:1"}}) == 403);
  CHECK_THROWS_WITH(Client(co), Catch::Contains("declined"));
  CHECK(upgrade_status(s, {{"Origin", "http://" + host_of(s)}}) == 101);
  co.headers["Origin"] = "http://" + host_of(s);
  Client c(co);
  CHECK(c.read(5));
  CHECK(s.stats().connections == 2);  // the raw upgrade and this client
}

TEST_CASE("the page's messages are validated, and a bad one closes that connection only") {
  Server s(options());
  ClientOptions co;
  co.port = s.port();
  Client good(co), big(co), bad(co);
  for (Client* c : {&good, &big, &bad}) REQUIRE(c->read(5));  // hello
  good.send_text(R"({"type":"ping","id":5})");
  auto pong = good.read(5);
  REQUIRE(pong);
  CHECK(pong->data == "pong 5");

  big.send_text(std::string(kMaxClientMessageBytes + 100, 'x'));
  CHECK_FALSE(big.read(5));
  CHECK(big.closed());
  CHECK(big.close_code() == 1009);  // too big

  bad.send_text(R"({"type":"set_level","level":9})");
  CHECK_FALSE(bad.read(5));
  CHECK(bad.closed());
  CHECK(bad.close_code() == 1008);  // policy
  CHECK_THAT(bad.close_reason(), Catch::Contains("not in 0..4"));

  // The server goes on for the others.
  s.publish(text_message("still here"));
  auto m = good.read(5);
  REQUIRE(m);
  CHECK(m->data == "still here");
  CHECK(s.stats().rejected >= 2);
}

TEST_CASE("a client that does not read loses frames, the publisher never waits") {
  ServerOptions o = options();
  o.queue_messages = 64;
  Server s(o);
  ClientOptions co;
  co.port = s.port();
  Client slow(co);
  REQUIRE(slow.read(5));  // connected: the hello
  const std::string frame(64 << 10, 'f');
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 4000; ++i) s.publish(binary_message(frame));  // 256 MB at a client that never reads
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  CHECK(secs < 2.0);  // 4000 enqueues, not 256 MB of socket writes
  CHECK(s.stats().dropped > 3000);
  // It is told how many it lost, and the stream goes on.
  bool told = false;
  for (int i = 0; i < 200 && !told; ++i) {
    auto m = slow.read(3);
    if (!m) break;
    told = !m->binary && m->data.find("\"dropped\"") != std::string::npos;
  }
  CHECK(told);
}
