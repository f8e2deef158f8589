// Session files: bit-exact round trip, chunking, annotation append/remove.
#include <bisector/replay/session.h>

#include <catch2/catch.hpp>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <thread>
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::replay;

namespace {

std::string tmp_path(const std::string& name) {
  std::filesystem::create_directories(BISECTOR_TEST_TMP);
  return std::string(BISECTOR_TEST_TMP) + "/session_" + name + ".bsn";
}

// 16 sensors per frame at `rate`, smooth motion, a few non-ok statuses.
std::vector<SensorSample> make_samples(int frames, double rate = 240.0, double t0 = 100.0) {
  std::vector<SensorSample> v;
  for (int f = 0; f < frames; ++f) {
    for (uint16_t id = 0; id < 16; ++id) {
      SensorSample s;
      s.sensor_id = id;
      s.frame_no = uint64_t(5000 + f);
      s.host_time = t0 + f / rate;
      s.device_time = f / rate + 0.25;
      s.position = {0.1 * id + std::sin(f * 0.01), 0.2 * std::cos(f * 0.013 + id), 1.0 + 1e-3 * f};
      s.orientation = Eigen::Quaterniond(
          Eigen::AngleAxisd(0.01 * f + id, Eigen::Vector3d(0.3, 0.4, 0.866).normalized()));
      s.quality = float(0.5 + 0.03 * id);
      s.status = (f + id) % 37 == 0 ? SensorStatus::out_of_range : SensorStatus::ok;
      v.push_back(s);
    }
  }
  return v;
}

template <typename T>
auto bits(T v) {
  if constexpr (sizeof(T) == 8)
    return std::bit_cast<uint64_t>(v);
  else
    return std::bit_cast<uint32_t>(v);
}

void require_same(const SensorSample& a, const SensorSample& b) {
  REQUIRE(a.sensor_id == b.sensor_id);
  REQUIRE(a.status == b.status);
  REQUIRE(bits(a.quality) == bits(b.quality));
  REQUIRE(a.frame_no == b.frame_no);
  REQUIRE(bits(a.device_time) == bits(b.device_time));
  REQUIRE(bits(a.host_time) == bits(b.host_time));
  for (int i = 0; i < 3; ++i) REQUIRE(bits(a.position[i]) == bits(b.position[i]));
  for (int i = 0; i < 4; ++i)
    REQUIRE(bits(a.orientation.coeffs()[i]) == bits(b.orientation.coeffs()[i]));
}

SessionMetadata make_meta() {
  SessionMetadata m;
  m.subject = "subject 07 (Zoë)";
  m.object = "box";
  m.notes = "line one\nline two, with \"quotes\"";
  m.sample_rate = 240.0;
  m.extra = {{"generator", "test"}, {"seed", "42"}, {"empty", ""}};
  return m;
}

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

}  // namespace

TEST_CASE("a session round-trips bit-exact: samples, annotations, events, metadata, rig") {
  const std::string path = tmp_path("roundtrip");
  std::vector<SensorSample> in = make_samples(100);
  // Values a lossy format would mangle: NaN with a payload, -0, denormals, infinities.
  in[3].position.x() = std::bit_cast<double>(uint64_t(0x7ff8dead0000beefULL));
  in[4].position.y() = -0.0;
  in[5].device_time = std::numeric_limits<double>::denorm_min();
  in[6].quality = -std::numeric_limits<float>::infinity();
  in[7].status = SensorStatus::invalid;
  in[8].status = SensorStatus::missing;
  in[9].status = SensorStatus::distorted;
  in[10].frame_no = UINT64_MAX;
  in[11].sensor_id = 65535;
  const RigConfig rig = default_rig();
  drivers::SourceEvent ev{drivers::SourceEvent::Kind::dropped_frames, 100.1, 3, "counter jumped"};
  drivers::SourceEvent ev2{drivers::SourceEvent::Kind::info, 100.2, 0, std::string(300, 'x')};
  uint32_t id1 = 0, id2 = 0;
  {
    SessionWriter w(path, make_meta(), rig);
    w.write(std::vector<SensorSample>(in.begin(), in.begin() + 500));
    w.write_event(ev);
    id1 = w.annotate({0, 100.05, 100.2, "pick_up", "box"});
    w.write(std::vector<SensorSample>(in.begin() + 500, in.end()));
    w.write_event(ev2);
    id2 = w.annotate({0, 100.3, 100.4, "other:wave", ""});
    w.close();
    REQUIRE(w.bytes_written() == std::filesystem::file_size(path));
    REQUIRE(w.samples_written() == in.size());
    REQUIRE(w.samples_flushed() == in.size());
  }
  CHECK(id1 == 1);
  CHECK(id2 == 2);
  auto rs = read_session(path);
  REQUIRE(rs.ok());
  REQUIRE_FALSE(rs->damage);
  const Session& s = rs->session;
  CHECK(s.format_version == kSessionFormatVersion);
  CHECK(s.metadata.subject == make_meta().subject);
  CHECK(s.metadata.object == "box");
  CHECK(s.metadata.notes == make_meta().notes);
  CHECK(s.metadata.sample_rate == 240.0);
  CHECK(s.metadata.extra == make_meta().extra);
  CHECK(rig_to_toml(s.rig) == rig_to_toml(rig));
  REQUIRE(s.samples.size() == in.size());
  for (size_t i = 0; i < in.size(); ++i) require_same(s.samples[i], in[i]);
  REQUIRE(s.annotations.size() == 2);
  CHECK(s.annotations[0].id == 1);
  CHECK(bits(s.annotations[0].start) == bits(100.05));
  CHECK(bits(s.annotations[0].end) == bits(100.2));
  CHECK(s.annotations[0].label == "pick_up");
  CHECK(s.annotations[0].object == "box");
  CHECK(s.annotations[1].label == "other:wave");
  REQUIRE(s.events.size() == 2);
  CHECK(s.events[0].kind == ev.kind);
  CHECK(s.events[0].time == ev.time);
  CHECK(s.events[0].count == 3);
  CHECK(s.events[0].message == ev.message);
  CHECK(s.events[1].message == ev2.message);
  CHECK(session_start(s) == in.front().host_time);
}

TEST_CASE("the writer cuts a chunk per flush_interval of sample time, on frame boundaries") {
  const std::string path = tmp_path("chunks");
  const auto in = make_samples(240);  // 1 s
  {
    SessionWriter w(path, make_meta(), default_rig());
    w.write(in);
  }
  auto r = SessionReader::open(path);
  REQUIRE(r.ok());
  SessionRecord rec;
  std::vector<std::vector<SensorSample>> chunks;
  while ((*r)->next(rec))
    if (rec.kind == SessionRecord::Kind::samples) chunks.push_back(rec.samples);
  REQUIRE_FALSE((*r)->damage());
  REQUIRE(chunks.size() == 10);
  for (size_t c = 0; c < chunks.size(); ++c) {
    REQUIRE(chunks[c].size() % 16 == 0);  // whole frames only
    const double span = chunks[c].back().host_time - chunks[c].front().host_time;
    CHECK(span < 0.1);
    if (c + 1 < chunks.size())
      CHECK(chunks[c + 1].front().host_time - chunks[c].front().host_time >= 0.1 - 1e-9);
  }
}

TEST_CASE("every full chunk is in the file while the writer is still open") {
  const std::string path = tmp_path("open_writer");
  const auto in = make_samples(90);  // 0.375 s: three full chunks and a pending one
  SessionWriter w(path, make_meta(), default_rig());
  w.write(in);
  REQUIRE(w.samples_flushed() == 72 * 16);
  REQUIRE(std::filesystem::file_size(path) == w.bytes_written());
  auto rs = read_session(path);
  REQUIRE(rs.ok());
  REQUIRE_FALSE(rs->damage);
  REQUIRE(rs->session.samples.size() == w.samples_flushed());
  w.flush();
  auto rs2 = read_session(path);
  REQUIRE(rs2->session.samples.size() == in.size());
}

TEST_CASE("the writer's own thread syncs the header, about once per sync_interval, and close") {
  const std::string path = tmp_path("syncs");
  const auto in = make_samples(240);
  {
    SessionWriterOptions o;
    o.sync_interval = 0.05;
    SessionWriter w(path, make_meta(), default_rig(), o);
    // The header's sync is asked for at once and done off this thread.
    for (int i = 0; i < 400 && w.syncs() == 0; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    CHECK(w.syncs() == 1);
    // Nothing written since: nothing to sync, however long we wait.
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    CHECK(w.syncs() == 1);
    // Data in 0.1 s chunks over about 0.5 s of wall time: several periodic syncs.
    const auto t0 = std::chrono::steady_clock::now();
    for (size_t i = 0; i < in.size(); ++i) {
      w.write(in[i]);
      if (i % (16 * 24) == 0) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const uint64_t periodic = w.syncs() - 1;
    CHECK(periodic >= 2);
    CHECK(double(periodic) <= wall / 0.05 + 1);  // never more often than asked
    const uint64_t before_close = w.syncs();
    w.close();
    CHECK(w.syncs() >= before_close + 1);  // close makes the last chunk durable itself
  }
  SessionWriterOptions off;
  off.sync_interval = 0;
  SessionWriter w(path, make_meta(), default_rig(), off);
  w.write(in);
  w.close();
  CHECK(w.syncs() == 0);
  auto rs = read_session(path);
  REQUIRE(rs.ok());
  CHECK(rs->session.samples.size() == in.size());
}

TEST_CASE("annotations are appended and removed without rewriting samples") {
  const std::string path = tmp_path("annotate");
  {
    SessionWriter w(path, make_meta(), default_rig());
    w.write(make_samples(60));
    w.annotate({0, 100.0, 100.1, "hold", "box"});
  }
  const std::string before = slurp(path);
  auto id = append_annotation(path, {0, 100.1, 100.2, "put_down", "box"});
  REQUIRE(id.ok());
  CHECK(*id == 2);
  REQUIRE(remove_annotation(path, 1).ok());
  auto id3 = append_annotation(path, {0, 100.15, 100.2, "pick_up", ""});
  REQUIRE(id3.ok());
  CHECK(*id3 == 3);  // ids are never reused
  const std::string after = slurp(path);
  REQUIRE(after.size() > before.size());
  CHECK(after.compare(0, before.size(), before) == 0);  // only appended

  auto rs = read_session(path);
  REQUIRE(rs.ok());
  REQUIRE_FALSE(rs->damage);
  REQUIRE(rs->session.annotations.size() == 2);
  CHECK(rs->session.annotations[0].id == 2);
  CHECK(rs->session.annotations[0].label == "put_down");
  CHECK(rs->session.annotations[1].id == 3);
  CHECK(rs->session.samples.size() == 60 * 16);

  const Status again = remove_annotation(path, 1);
  REQUIRE_FALSE(again.ok());
  CHECK_THAT(again.error().to_string(),
             Catch::Contains("no annotation 1") && Catch::Contains("2, 3"));
  auto bad = append_annotation(path, {0, 5.0, 4.0, "hold", ""});
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("start <= end"));
  auto unlabelled = append_annotation(path, {0, 4.0, 5.0, "", ""});
  REQUIRE_FALSE(unlabelled.ok());
}

TEST_CASE("annotating a damaged session is refused with the damage offset") {
  const std::string path = tmp_path("annotate_damaged");
  {
    SessionWriter w(path, make_meta(), default_rig());
    w.write(make_samples(60));
  }
  const auto size = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, size - 5);
  const std::string before = slurp(path);
  auto id = append_annotation(path, {0, 100.0, 100.1, "hold", ""});
  REQUIRE_FALSE(id.ok());
  CHECK_THAT(id.error().message, Catch::Contains("damaged"));
  REQUIRE(id.error().offset.has_value());
  CHECK(*id.error().offset < size);
  CHECK(id.error().where == path);
  CHECK(slurp(path) == before);  // untouched
  CHECK_FALSE(remove_annotation(path, 1).ok());
}

TEST_CASE("the streaming reader can scan without decoding samples") {
  const std::string path = tmp_path("scan");
  {
    SessionWriter w(path, make_meta(), default_rig());
    w.write(make_samples(100));
  }
  auto r = SessionReader::open(path);
  REQUIRE(r.ok());
  SessionRecord rec;
  uint64_t bytes = (*r)->header().records_offset;
  int chunks = 0;
  while ((*r)->next(rec, false)) {
    CHECK(rec.samples.empty());
    CHECK(rec.offset == bytes);
    bytes += rec.size;
    ++chunks;
  }
  CHECK(chunks == 5);
  CHECK(bytes == std::filesystem::file_size(path));
  CHECK((*r)->offset() == bytes);
  CHECK_FALSE((*r)->damage());
}

TEST_CASE("summarize counts frames, statuses, gaps and events") {
  Session s;
  s.rig = default_rig();
  s.metadata.sample_rate = 240.0;
  s.samples = make_samples(48);
  // Drop one sensor reading from one frame and skip two frame numbers after frame 10.
  s.samples.erase(s.samples.begin() + 20 * 16 + 3);
  for (auto& x : s.samples)
    if (x.frame_no > 5010) x.frame_no += 2;
  s.events.push_back({drivers::SourceEvent::Kind::dropped_frames, 100.05, 2, ""});
  const SessionSummary sum = summarize(s);
  CHECK(sum.samples == 48 * 16 - 1);
  CHECK(sum.frames == 48);
  CHECK(sum.frame_gaps == 2);
  CHECK(sum.missing_samples == 1);
  CHECK(sum.dropped_frames == 2);
  CHECK(sum.events.at("dropped_frames") == 1);
  CHECK(sum.duration == Approx(47 / 240.0));
  CHECK(sum.measured_rate == Approx(240.0));
  REQUIRE(sum.sensors.size() == 16);
  CHECK(sum.sensors[0].on == "head");
  uint64_t oor = 0;
  for (const auto& sn : sum.sensors) oor += sn.status[size_t(SensorStatus::out_of_range)];
  CHECK(oor > 0);
}
