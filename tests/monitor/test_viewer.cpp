// The viewer's and review's API on a real server: validation of every request the page can
// make, labelling through the session file's append-only path, the IBS of a frame, and the
// review's promote and reject writing the database as `bisector db promote` / `reject` do.
#include <bisector/monitor/client.h>
#include <bisector/monitor/protocol.h>
#include <bisector/monitor/viewer.h>
#include <bisector/recognizer/database.h>
#include <bisector/replay/session.h>
#include <bisector/synth/generator.h>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "../recognizer/db_test_support.h"
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::monitor;
namespace fs = std::filesystem;

namespace {

std::string clip_session() {
  const fs::path p = fs::path(BISECTOR_TEST_TMP) / "monitor-viewer.bsn";
  for (const auto& spec : synth::default_dataset_specs(1, 185, 30.0))
    if (spec.object == "box") {
      synth::write_session(p.string(), synth::generate_clip(spec));
      break;
    }
  return p.string();
}

std::string web_dir() {
  const fs::path d = fs::path(BISECTOR_TEST_TMP) / "monitor-web-viewer";
  fs::create_directories(d);
  std::ofstream(d / "index.html") << "<!doctype html>";
  return d.string();
}

const std::map<std::string, std::string> kJson = {{"Content-Type", "application/json"}};

// A Viewer behind a real server on a free loopback port (the server goes first at the end).
struct Served {
  Viewer viewer;
  std::unique_ptr<Server> server;
  uint16_t port = 0;
  explicit Served(const ViewerOptions& vo) : viewer(vo) {
    ServerOptions so;
    so.web_dir = web_dir();
    viewer.attach(so);
    server = std::make_unique<Server>(so);
    viewer.started(*server);
    port = server->port();
  }
};

}  // namespace

TEST_CASE("viewer: the session, its frames, the IBS of a frame, labelling a range") {
  const std::string path = clip_session();
  ViewerOptions vo;
  vo.session = path;
  vo.cfg = default_pipeline_config();
  Served served(vo);
  Viewer& viewer = served.viewer;
  const uint16_t port = served.port;

  auto info = http_get("127.0.0.1", port, "/api/session");
  REQUIRE(info.status == 200);
  const auto j = nlohmann::json::parse(info.body);
  const double duration = j["duration"].get<double>();
  CHECK(duration > 1.0);
  const size_t before = j["annotations"].size();

  auto frames = http_get("127.0.0.1", port, "/api/frames");
  REQUIRE(frames.status == 200);
  REQUIRE(frames.body.size() % 460 == 0);
  CHECK(frames.body.size() / 460 >= static_cast<size_t>(duration * 25));  // about 30 a second
  CHECK(decode_binary(frames.body.substr(0, 460)).ok());

  SECTION("the IBS of a frame") {
    auto ibs = http_get("127.0.0.1", port, "/api/ibs?t=" + std::to_string(duration / 2) + "&level=2");
    REQUIRE(ibs.status == 200);
    auto m = decode_binary(ibs.body);
    REQUIRE(m.ok());
    const auto& f = std::get<IbsFrame>(*m);
    CHECK(f.level == 2);
    CHECK(f.faces.size() > 10);
    CHECK(http_get("127.0.0.1", port, "/api/ibs?t=abc&level=2").status == 400);
    CHECK(http_get("127.0.0.1", port, "/api/ibs?t=1&level=5").status == 400);
    CHECK(http_get("127.0.0.1", port, "/api/ibs?t=1").status == 400);
  }

  SECTION("labelling: bad requests change nothing, a good one is appended to the file") {
    auto post = [&](const std::string& body, const std::map<std::string, std::string>& h = kJson) {
      return http_post("127.0.0.1", port, "/api/annotate", body, h).status;
    };
    // Another site's form (no JSON type) or page (its Origin) is refused before the API.
    CHECK(post(R"({"start":0.5,"end":1,"label":"x"})", {}) == 403);
    CHECK(post(R"({"start":0.5,"end":1,"label":"x"})", {{"Content-Type", "application/json"}, {"Origin", "http://evil.example"}}) == 403);
    CHECK(post("not json") == 400);
    CHECK(post(R"({"start":0.5,"end":1})") == 400);
    CHECK(post(R"({"start":0.5,"end":1,"label":"x","more":1})") == 400);
    CHECK(post(R"({"start":"0.5","end":1,"label":"x"})") == 400);
    CHECK(post(R"({"start":1,"end":0.5,"label":"x"})") == 400);
    CHECK(post(R"({"start":-1,"end":0.5,"label":"x"})") == 400);
    CHECK(post(R"({"start":0.5,"end":1e9,"label":"x"})") == 400);
    CHECK(post(R"({"start":0.5,"end":1,"label":"../etc"})") == 400);
    CHECK(post(R"({"start":0.5,"end":1,"label":""})") == 400);
    CHECK(replay::read_session(path)->session.annotations.size() == before);

    REQUIRE(post(R"({"start":0.5,"end":1.25,"label":"hold"})") == 200);
    const auto rs = replay::read_session(path);
    REQUIRE(rs->session.annotations.size() == before + 1);
    const auto& a = rs->session.annotations.back();
    const double t0 = replay::session_start(rs->session);
    CHECK(a.label == "hold");
    CHECK(a.start - t0 == Approx(0.5));
    CHECK(a.end - t0 == Approx(1.25));
  }
  viewer.shutdown();
}

TEST_CASE("review needs a database that exists") {
  ViewerOptions vo;
  vo.db = (fs::path(BISECTOR_TEST_TMP) / "no-such.db").string();
  CHECK_THROWS_WITH(Viewer(vo), Catch::Contains("no such database"));
}

TEST_CASE("review: rejecting and promoting logged interactions, as bisector db does") {
  using recognizer::LogState;
  for (const std::string& target : test::fresh_targets("monitor_review")) {
    INFO(target);
    std::vector<int64_t> id;
    {
      auto db = recognizer::Database::open(target);
      REQUIRE(db.ok());
      for (const char* label : {"pick_up", "hold", "put_down"}) {
        recognizer::LoggedInteraction e;
        e.label = label, e.start = 1.0 + id.size(), e.end = e.start + 1, e.score = 0.01;
        e.source = "replay:/no/such/recording.bsn";
        e.keyframes = {test::uniform_feature(0.3f)};
        id.push_back(*db->log_interaction(e));
      }
    }
    ViewerOptions vo;
    vo.db = target;
    Served served(vo);
    REQUIRE(served.viewer.mode() == "review");
    const uint16_t port = served.port;
    auto post = [&](const std::string& path, const std::string& body, const std::map<std::string, std::string>& h = kJson) {
      return http_post("127.0.0.1", port, path, body, h);
    };
    const std::string a = std::to_string(id[0]), b = std::to_string(id[1]), c = std::to_string(id[2]);

    // Refused before the database: another site, bad bodies.
    CHECK(post("/api/reject", R"({"id":)" + a + R"(,"reason":""})", {}).status == 403);
    CHECK(post("/api/reject", "not json").status == 400);
    CHECK(post("/api/reject", R"({"id":)" + a + "}").status == 400);
    CHECK(post("/api/reject", R"({"id":)" + a + R"(,"reason":"x","label":"hold"})").status == 400);
    CHECK(post("/api/reject", R"({"id":)" + a + R"(,"reason":"bell"})").status == 400);
    CHECK(post("/api/reject", R"({"id":-1,"reason":""})").status == 400);
    CHECK(http_get("127.0.0.1", port, "/api/reject").status == 404);
    // Refused by the database: 409 with its reason, naming the id.
    auto unknown = post("/api/reject", R"({"id":999,"reason":""})");
    CHECK(unknown.status == 409);
    CHECK_THAT(unknown.body, Catch::Contains("no logged interaction with id 999"));
    {
      auto db = recognizer::Database::open(target);
      CHECK(db->info()->log_rejected == 0);
    }

    auto ok = post("/api/reject", R"({"id":)" + a + R"(,"reason":"no contact"})");
    REQUIRE(ok.status == 200);
    const auto j = nlohmann::json::parse(ok.body);
    CHECK(j["id"] == id[0]);
    CHECK(j["state"] == "rejected");
    CHECK(j["reason"] == "no contact");
    auto again = post("/api/reject", R"({"id":)" + a + R"(,"reason":"twice"})");
    CHECK(again.status == 409);
    CHECK_THAT(again.body, Catch::Contains("logged interaction " + a) && Catch::Contains("already rejected"));
    auto promote_rejected = post("/api/promote", R"({"id":)" + a + R"(,"label":"hold"})");
    CHECK(promote_rejected.status == 409);
    CHECK_THAT(promote_rejected.body, Catch::Contains("cannot be promoted"));
    REQUIRE(post("/api/promote", R"({"id":)" + c + R"(,"label":"put_down"})").status == 200);
    CHECK(post("/api/reject", R"({"id":)" + c + R"(,"reason":""})").status == 409);

    // The page's list shows each entry's state.
    auto log = http_get("127.0.0.1", port, "/api/log");
    REQUIRE(log.status == 200);
    std::map<int64_t, std::pair<std::string, std::string>> state;
    const auto rows = nlohmann::json::parse(log.body);
    for (const auto& row : rows["log"])
      state[row["id"].get<int64_t>()] = {row["state"].get<std::string>(), row["reject_reason"].get<std::string>()};
    CHECK(state[id[0]] == std::pair<std::string, std::string>{"rejected", "no contact"});
    CHECK(state[id[1]].first == "logged");
    CHECK(state[id[2]].first == "promoted");
    served.viewer.shutdown();

    // The same verdict through the command line on the other entry: the same record.
    const std::string cmd = std::string(BISECTOR_BINARY) + " db reject " + b + " --reason 'no contact' --db '" + target + "' >/dev/null 2>&1";
    REQUIRE(std::system(cmd.c_str()) == 0);
    auto db = recognizer::Database::open(target);
    REQUIRE(db.ok());
    auto rejected = db->list_log(0, LogState::rejected);
    REQUIRE(rejected.ok());
    REQUIRE(rejected->size() == 2);
    const auto& by_cli = (*rejected)[0];
    const auto& by_page = (*rejected)[1];
    CHECK(by_page.id == id[0]);
    CHECK(by_cli.id == id[1]);
    CHECK(by_page.reject_reason == by_cli.reject_reason);
    CHECK(by_page.rejected_at.has_value());
    CHECK(by_cli.rejected_at.has_value());
    CHECK_FALSE(by_page.promoted_clip.has_value());
    CHECK(by_page.label == "pick_up");  // the entry itself unchanged
    CHECK(db->info()->log_rejected == 2);
  }
}
