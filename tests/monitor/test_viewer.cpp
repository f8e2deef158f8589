// The viewer's and review's API on a real server: validation of every request the page can
// make, labelling through the session file's append-only path, the IBS of a frame.
#include <bisector/monitor/client.h>
#include <bisector/monitor/protocol.h>
#include <bisector/monitor/viewer.h>
#include <bisector/replay/session.h>
#include <bisector/synth/generator.h>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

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

}  // namespace

TEST_CASE("viewer: the session, its frames, the IBS of a frame, labelling a range") {
  const std::string path = clip_session();
  ViewerOptions vo;
  vo.session = path;
  vo.cfg = default_pipeline_config();
  Viewer viewer(vo);
  ServerOptions so;
  so.web_dir = web_dir();
  viewer.attach(so);
  Server server(so);
  viewer.started(server);
  const uint16_t port = server.port();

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
