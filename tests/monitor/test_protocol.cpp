// The monitor's message schema: round trips, limits, bad input.
#include <bisector/monitor/protocol.h>

#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <limits>

using namespace bisector::monitor;

namespace {

IbsFrame small_ibs() {
  IbsFrame m;
  m.time = 1.25;
  m.frame_no = 99;
  m.level = 2;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  m.region = {3, 13};
  m.weight = {1.0f, 0.25f};
  return m;
}

void put_u32(std::string& s, size_t at, uint32_t v) { std::memcpy(s.data() + at, &v, 4); }

}  // namespace

TEST_CASE("poses frames round-trip with every part") {
  PosesFrame m;
  m.time = 12.5;
  m.frame_no = 1234567890123ULL;
  for (size_t i = 0; i < m.parts.size(); ++i) {
    m.parts[i].position = {0.1f * static_cast<float>(i), -1.0f, 2.5f};
    m.parts[i].orientation = {0.5f, 0.5f, -0.5f, 0.5f};
    m.parts[i].status = static_cast<PartStatus>(i % (static_cast<size_t>(kLastPartStatus) + 1));
  }
  const std::string b = encode(m);
  CHECK(b.size() == kHeaderSize + 17 + 15 * 29);
  CHECK(b.substr(0, 4) == "BSMN");
  auto d = decode_binary(b);
  REQUIRE(d.ok());
  const auto& p = std::get<PosesFrame>(*d);
  CHECK(p.time == 12.5);
  CHECK(p.frame_no == m.frame_no);
  for (size_t i = 0; i < m.parts.size(); ++i) {
    CHECK(p.parts[i].position == m.parts[i].position);
    CHECK(p.parts[i].orientation == m.parts[i].orientation);
    CHECK(p.parts[i].status == m.parts[i].status);
  }
}

TEST_CASE("IBS and mesh frames round-trip") {
  const IbsFrame m = small_ibs();
  const std::string b = encode(m);
  CHECK(b.size() == ibs_frame_bytes(4, 2));
  auto d = decode_binary(b);
  REQUIRE(d.ok());
  const auto& r = std::get<IbsFrame>(*d);
  CHECK(r.level == 2);
  CHECK(r.vertices == m.vertices);
  CHECK(r.faces == m.faces);
  CHECK(r.region == m.region);
  CHECK(r.weight == m.weight);

  MeshFrame mesh{m.vertices, m.faces};
  auto dm = decode_binary(encode(mesh));
  REQUIRE(dm.ok());
  CHECK(std::get<MeshFrame>(*dm).faces == mesh.faces);
}

TEST_CASE("the encoder refuses frames that break the schema") {
  IbsFrame m = small_ibs();
  m.faces[1][2] = 4;  // one past the vertices
  CHECK_THROWS_WITH(encode(m), Catch::Contains("vertex 4 of 4"));
  m = small_ibs();
  m.region[0] = 14;  // level 2 has 14 regions
  CHECK_THROWS_WITH(encode(m), Catch::Contains("region 14"));
  m = small_ibs();
  m.weight.pop_back();
  CHECK_THROWS(encode(m));
  m = small_ibs();
  m.vertices.resize(kMaxBinaryBytes / 12 + 1);
  CHECK_THROWS_WITH(encode(m), Catch::Contains("exceeds the limit"));
}

TEST_CASE("bad binary input is an error naming the offset") {
  const std::string good = encode(small_ibs());
  SECTION("a part status past the last one") {
    std::string b = encode(PosesFrame{});
    const size_t status_at = kHeaderSize + 17 + 28;  // the first part's status byte
    b[status_at] = static_cast<char>(static_cast<uint8_t>(kLastPartStatus) + 1);
    auto d = decode_binary(b);
    REQUIRE_FALSE(d.ok());
    CHECK_THAT(d.error().message, Catch::Contains("part status 6 unknown"));
    b[status_at] = static_cast<char>(kLastPartStatus);
    CHECK(decode_binary(b).ok());
  }
  SECTION("every truncation") {
    for (size_t n = 0; n < good.size(); ++n) CHECK_FALSE(decode_binary(good.substr(0, n)).ok());
  }
  SECTION("trailing bytes") {
    auto d = decode_binary(good + "x");
    REQUIRE_FALSE(d.ok());
    CHECK_THAT(d.error().message, Catch::Contains("needs"));
  }
  SECTION("wrong magic, version, kind") {
    std::string b = good;
    b[0] = 'X';
    CHECK_THAT(decode_binary(b).error().message, Catch::Contains("BSMN"));
    b = good;
    b[4] = static_cast<char>(kSchemaVersion + 1);
    CHECK_THAT(decode_binary(b).error().message,
               Catch::Contains("schema version " + std::to_string(kSchemaVersion + 1)));
    b = good;
    b[6] = 9;
    auto d = decode_binary(b);
    CHECK_THAT(d.error().message, Catch::Contains("unknown frame kind 9"));
    CHECK(d.error().offset == 6u);
  }
  SECTION("an index out of range") {
    std::string b = good;
    const size_t faces_at = kHeaderSize + 17 + 8 + 4 * 12;
    put_u32(b, faces_at, 7);
    auto d = decode_binary(b);
    REQUIRE_FALSE(d.ok());
    CHECK_THAT(d.error().message, Catch::Contains("vertex index 7"));
    CHECK(d.error().offset == faces_at);
  }
  SECTION("a huge count does not allocate") {
    std::string b = good;
    put_u32(b, kHeaderSize + 17, 0xFFFFFFFFu);
    CHECK_FALSE(decode_binary(b).ok());
  }
  SECTION("non-finite numbers") {
    std::string b = good;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(b.data() + kHeaderSize + 25, &nan, 4);
    CHECK_THAT(decode_binary(b).error().message, Catch::Contains("finite"));
  }
}

TEST_CASE("page messages: the valid ones") {
  auto h = parse_client_message(R"({"type":"hello","schema":1})");
  REQUIRE(h.ok());
  CHECK(std::get<ClientHello>(*h).schema == 1);
  auto l = parse_client_message(R"({"level":4,"type":"set_level"})");
  REQUIRE(l.ok());
  CHECK(std::get<SetLevel>(*l).level == 4);
  auto p = parse_client_message(R"({"type":"ping","id":77})");
  REQUIRE(p.ok());
  CHECK(std::get<Ping>(*p).id == 77);
}

TEST_CASE("page messages: size, syntax, schema and ranges are checked") {
  auto reason = [](const std::string& s) {
    auto r = parse_client_message(s);
    REQUIRE_FALSE(r.ok());
    return r.error().message;
  };
  CHECK_THAT(reason(std::string(kMaxClientMessageBytes + 1, ' ')), Catch::Contains("exceeds the limit"));
  CHECK_THAT(reason("{\"type\":"), Catch::Contains("not valid JSON"));
  CHECK_THAT(reason("[1,2]"), Catch::Contains("not a JSON object"));
  CHECK_THAT(reason(R"({"kind":"ping"})"), Catch::Contains("\"type\""));
  CHECK_THAT(reason(R"({"type":"rm -rf","id":1})"), Catch::Contains("unknown message type"));
  CHECK_THAT(reason(R"({"type":"set_level","level":5})"), Catch::Contains("not in 0..4"));
  CHECK_THAT(reason(R"({"type":"set_level","level":-1})"), Catch::Contains("not in 0..4"));
  CHECK_THAT(reason(R"({"type":"set_level","level":1.5})"), Catch::Contains("integer"));
  CHECK_THAT(reason(R"({"type":"set_level","level":"1"})"), Catch::Contains("integer"));
  CHECK_THAT(reason(R"({"type":"set_level"})"), Catch::Contains("exactly the fields"));
  CHECK_THAT(reason(R"({"type":"ping","id":1,"extra":true})"), Catch::Contains("exactly the fields"));
  CHECK_THAT(reason(R"({"type":"hello","schema":0})"), Catch::Contains("not in 1..1000"));
}

TEST_CASE("review commands: the bodies of /api/promote and /api/reject") {
  auto p = parse_promote_request(R"({"id":12,"label":"pick_up"})");
  REQUIRE(p.ok());
  CHECK(p->id == 12);
  CHECK(p->label == "pick_up");
  auto r = parse_reject_request(R"({"reason":"no contact, the hand passed by","id":3})");
  REQUIRE(r.ok());
  CHECK(r->id == 3);
  CHECK(r->reason == "no contact, the hand passed by");
  auto empty = parse_reject_request(R"({"id":3,"reason":""})");
  REQUIRE(empty.ok());
  CHECK(empty->reason.empty());
  auto utf8 = parse_reject_request(R"({"id":3,"reason":"Fehlalarm – Schatten"})");
  REQUIRE(utf8.ok());

  auto why = [](const auto& res) {
    REQUIRE_FALSE(res.ok());
    return res.error().message;
  };
  auto reject = [&](const std::string& body) { return why(parse_reject_request(body)); };
  CHECK_THAT(reject("not json"), Catch::Contains("not a JSON object"));
  CHECK_THAT(reject("[3]"), Catch::Contains("not a JSON object"));
  CHECK_THAT(reject(R"({"id":3})"), Catch::Contains("exactly the fields \"id\", \"reason\""));
  CHECK_THAT(reject(R"({"id":3,"reason":"x","label":"y"})"), Catch::Contains("exactly the fields"));
  CHECK_THAT(reject(R"({"id":3,"why":"x"})"), Catch::Contains("lacks \"reason\""));
  CHECK_THAT(reject(R"({"id":"3","reason":"x"})"), Catch::Contains("id must be an integer"));
  CHECK_THAT(reject(R"({"id":3.5,"reason":"x"})"), Catch::Contains("id must be an integer"));
  CHECK_THAT(reject(R"({"id":0,"reason":"x"})"), Catch::Contains("1..2^62"));
  CHECK_THAT(reject(R"({"id":-4,"reason":"x"})"), Catch::Contains("1..2^62"));
  CHECK_THAT(reject(R"({"id":18446744073709551615,"reason":"x"})"), Catch::Contains("1..2^62"));
  CHECK_THAT(reject(R"({"id":3,"reason":7})"), Catch::Contains("reason must be a string"));
  CHECK_THAT(reject(R"({"id":3,"reason":null})"), Catch::Contains("reason must be a string"));
  CHECK_THAT(reject(R"({"id":3,"reason":"a\u001b[31mred"})"), Catch::Contains("control characters"));
  CHECK_THAT(reject(R"({"id":3,"reason":"two\nlines"})"), Catch::Contains("control characters"));
  CHECK_THAT(reject("{\"id\":3,\"reason\":\"" + std::string(kMaxReasonBytes + 1, 'x') + "\"}"),
             Catch::Contains("exceeds the limit of 500"));
  CHECK(parse_reject_request("{\"id\":3,\"reason\":\"" + std::string(kMaxReasonBytes, 'x') + "\"}").ok());
  CHECK_THAT(reject("{\"id\":3,\"reason\":\"\xff\xfe\"}"), Catch::Contains("not a JSON object"));  // not UTF-8

  auto promote = [&](const std::string& body) { return why(parse_promote_request(body)); };
  CHECK_THAT(promote(R"({"id":3})"), Catch::Contains("exactly the fields \"id\", \"label\""));
  CHECK_THAT(promote(R"({"id":3,"label":"../etc"})"), Catch::Contains("label is a letter"));
  CHECK_THAT(promote(R"({"id":3,"label":""})"), Catch::Contains("label is a letter"));
  CHECK_THAT(promote(R"({"id":3,"label":5})"), Catch::Contains("label is a letter"));
  CHECK_THAT(promote(R"({"id":true,"label":"hold"})"), Catch::Contains("id must be an integer"));
  CHECK(valid_label("step_over"));
  CHECK_FALSE(valid_label(std::string(65, 'a')));
}
