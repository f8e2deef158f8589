// Damaged sessions: truncation at many offsets, flipped bytes, crafted bad records, hard header
// errors, and a recording process killed with SIGKILL mid-run.
#include <bisector/replay/session.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>
#include <catch2/catch.hpp>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::replay;

namespace {

std::string tmp_path(const std::string& name) {
  std::filesystem::create_directories(BISECTOR_TEST_TMP);
  // Per process: ctest runs this file's test cases in parallel, each writing its own fixture.
  return std::string(BISECTOR_TEST_TMP) + "/salvage_" + name + "_" + std::to_string(::getpid()) + ".bsn";
}

SensorSample sample_at(uint64_t i) {  // a deterministic stream: 16 sensors per frame, 240 Hz
  SensorSample s;
  s.sensor_id = uint16_t(i % 16);
  s.frame_no = i / 16;
  s.host_time = double(i / 16) / 240.0;
  s.device_time = s.host_time + 3.0;
  s.position = {double(i), -double(i) * 0.5, 1.0};
  s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(1e-3 * double(i), Eigen::Vector3d::UnitZ()));
  return s;
}

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}
void spit(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), std::streamsize(bytes.size()));
}

struct RecordInfo {
  uint64_t offset, end;
  uint64_t samples_before_end;  // samples in this and all earlier records
  size_t annotations_before_end;
};

// A small session of many records: chunks of 5 frames, an event and annotations between.
std::string make_damage_fixture(std::vector<RecordInfo>& records, uint64_t& records_offset) {
  const std::string path = tmp_path("fixture");
  {
    SessionWriterOptions o;
    o.flush_interval = 5 / 240.0;
    SessionWriter w(path, SessionMetadata{"s", "box", "", 240.0, {}}, default_rig(), o);
    for (uint64_t i = 0; i < 16 * 30; ++i) {
      w.write(sample_at(i));
      if (i == 16 * 12) w.write_event({drivers::SourceEvent::Kind::resync, 0.05, 7, "garbage"});
      if (i == 16 * 21) w.annotate({0, 0.0, 0.05, "hold", "box"});
    }
    w.annotate({0, 0.05, 0.1, "pick_up", ""});
  }
  const std::string bytes = slurp(path);
  auto r = SessionReader::from_memory(bytes, "fixture");
  REQUIRE(r.ok());
  records_offset = (*r)->header().records_offset;
  SessionRecord rec;
  uint64_t n = 0;
  size_t a = 0;
  while ((*r)->next(rec)) {
    n += rec.samples.size();
    if (rec.kind == SessionRecord::Kind::annotation_add) ++a;
    records.push_back({rec.offset, rec.offset + rec.size, n, a});
  }
  REQUIRE_FALSE((*r)->damage());
  REQUIRE(records.back().end == bytes.size());
  REQUIRE(records.size() > 8);
  return bytes;
}

void check_prefix(const Session& s, uint64_t n) {
  REQUIRE(s.samples.size() == n);
  for (uint64_t i = 0; i < n; ++i) {
    REQUIRE(s.samples[i].host_time == sample_at(i).host_time);
    REQUIRE(s.samples[i].position.x() == double(i));
  }
}

uint32_t le32(const std::string& b, size_t at) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= uint32_t(uint8_t(b[at + i])) << (8 * i);
  return v;
}
void put32(std::string& b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(char(v >> (8 * i)));
}
// A record as docs/session-format.md lays it out, built here independently of the writer.
std::string raw_record(const char* tag, const std::string& payload, uint32_t len_field) {
  std::string r(tag, 4);
  put32(r, len_field);
  std::string covered = r + payload;
  put32(r,
        uint32_t(crc32(0, reinterpret_cast<const Bytef*>(covered.data()), uInt(covered.size()))));
  return r + payload;
}

}  // namespace

TEST_CASE("truncation at any offset salvages every record before the cut and names its offset") {
  std::vector<RecordInfo> recs;
  uint64_t rec0 = 0;
  const std::string bytes = make_damage_fixture(recs, rec0);
  std::vector<uint64_t> cuts;
  for (uint64_t c = 0; c < rec0 + 200; ++c) cuts.push_back(c);  // header and the first records
  for (uint64_t c = rec0 + 200; c <= bytes.size(); c += 37) cuts.push_back(c);
  for (const auto& r : recs)
    for (int d = -13; d <= 13; ++d)
      if (int64_t(r.offset) + d >= 0 && r.offset + d <= bytes.size()) cuts.push_back(r.offset + d);
  for (uint64_t cut : cuts) {
    INFO("cut at " << cut);
    auto rs = read_session_from_memory(std::string_view(bytes).substr(0, cut), "cut");
    if (cut < rec0) {
      REQUIRE_FALSE(rs.ok());
      const std::string msg = rs.error().to_string();
      CHECK(rs.error().where == "cut");
      CHECK(rs.error().offset.has_value());
      if (cut == 0)
        CHECK_THAT(msg, Catch::Contains("empty"));
      else
        CHECK_THAT(msg, Catch::Contains("truncated header"));
      continue;
    }
    REQUIRE(rs.ok());
    uint64_t good_end = rec0, n = 0;
    size_t a = 0;
    for (const auto& r : recs)
      if (r.end <= cut) {
        good_end = r.end;
        n = r.samples_before_end;
        a = r.annotations_before_end;
      }
    check_prefix(rs->session, n);
    CHECK(rs->session.annotations.size() == a);
    if (cut == good_end) {
      CHECK_FALSE(rs->damage);
    } else {
      REQUIRE(rs->damage);
      CHECK(rs->damage->offset == good_end);
      CHECK_THAT(rs->damage->reason, Catch::Contains("truncated"));
    }
  }
}

TEST_CASE("a flipped byte in a record stops the read at that record") {
  std::vector<RecordInfo> recs;
  uint64_t rec0 = 0;
  const std::string bytes = make_damage_fixture(recs, rec0);
  for (size_t k = 0; k < recs.size(); ++k) {
    const auto& r = recs[k];
    const uint64_t size = r.end - r.offset;
    for (uint64_t at : {uint64_t(0), uint64_t(3), uint64_t(4), uint64_t(7), uint64_t(8),
                        uint64_t(11), uint64_t(12), size / 2, size - 1}) {
      for (uint8_t mask : {uint8_t(0x01), uint8_t(0x80), uint8_t(0xff)}) {
        INFO("record " << k << " byte " << at << " mask " << int(mask));
        std::string b = bytes;
        b[r.offset + at] = char(uint8_t(b[r.offset + at]) ^ mask);
        auto rs = read_session_from_memory(b, "flip");
        REQUIRE(rs.ok());
        REQUIRE(rs->damage);
        CHECK(rs->damage->offset == r.offset);
        check_prefix(rs->session, k == 0 ? 0 : recs[k - 1].samples_before_end);
      }
    }
  }
}

TEST_CASE("a flipped byte anywhere in the header is a hard error") {
  std::vector<RecordInfo> recs;
  uint64_t rec0 = 0;
  const std::string bytes = make_damage_fixture(recs, rec0);
  for (uint64_t at = 0; at < rec0; ++at) {
    INFO("header byte " << at);
    std::string b = bytes;
    b[at] = char(uint8_t(b[at]) ^ 0x10);
    auto rs = read_session_from_memory(b, "hdr");
    REQUIRE_FALSE(rs.ok());
    CHECK(rs.error().offset.has_value());
  }
}

TEST_CASE("hard errors name the file, the offset and the cause") {
  const std::string path = tmp_path("hard");
  {
    SessionWriter w(path, SessionMetadata{}, default_rig());
    for (uint64_t i = 0; i < 64; ++i) w.write(sample_at(i));
  }
  const std::string good = slurp(path);
  auto err_of = [&](const std::string& bytes) {
    spit(path, bytes);
    auto rs = read_session(path);
    REQUIRE_FALSE(rs.ok());
    CHECK(rs.error().where == path);
    return rs.error();
  };
  SECTION("cannot open") {
    auto rs = read_session(path + ".does-not-exist");
    REQUIRE_FALSE(rs.ok());
    CHECK_THAT(rs.error().to_string(),
               Catch::Contains("cannot open") && Catch::Contains("does-not-exist"));
  }
  SECTION("wrong magic") {
    const Error e = err_of("sensor_id,status\n1,ok\n" + std::string(100, 'x'));
    CHECK_THAT(e.message, Catch::Contains("wrong magic"));
    CHECK(e.offset == 0u);
  }
  SECTION("text-mode damage to the magic") {
    std::string b = good;
    b.erase(4, 1);  // "\r\n" -> "\n"
    CHECK_THAT(err_of(b).message, Catch::Contains("text-mode"));
  }
  SECTION("future version") {
    std::string b = good;
    b[8] = 2;
    const Error e = err_of(b);
    CHECK_THAT(e.message, Catch::Contains("format version 2 is newer"));
    CHECK(e.offset == 8u);
  }
  SECTION("truncated header") {
    const Error e = err_of(good.substr(0, 40));
    CHECK_THAT(e.message, Catch::Contains("truncated header"));
    CHECK(e.offset == 40u);
    CHECK_THAT(err_of(good.substr(0, 5)).message, Catch::Contains("truncated header"));
    CHECK_THAT(err_of(good.substr(0, 14)).message, Catch::Contains("truncated header"));
  }
  SECTION("header CRC mismatch") {
    std::string b = good;
    b[30] ^= 0x40;
    const Error e = err_of(b);
    CHECK_THAT(e.message, Catch::Contains("header CRC mismatch"));
    CHECK(e.offset == 16u);
  }
  SECTION("implausible header length") {
    std::string b = good;
    b[15] = char(0x7f);
    CHECK_THAT(err_of(b).message, Catch::Contains("implausible"));
  }
  SECTION("header with an invalid rig TOML") {
    std::string payload(8, '\0');                   // sample rate 0.0
    for (int i = 0; i < 4; ++i) put32(payload, 0);  // subject, object, notes, no extras
    put32(payload, 0);                              // base dir
    const std::string toml = "[bones.head\nlength = ";
    put32(payload, uint32_t(toml.size()));
    payload += toml;
    std::string b = good.substr(0, 12);
    put32(b, uint32_t(payload.size()));
    put32(b,
          uint32_t(crc32(0, reinterpret_cast<const Bytef*>(payload.data()), uInt(payload.size()))));
    b += payload;
    const Error e = err_of(b);
    CHECK_THAT(e.message, Catch::Contains("rig config in the header is invalid"));
    CHECK(e.offset == 20u);
  }
}

TEST_CASE("crafted records: unknown tags are skipped, absurd lengths and bad counts are damage") {
  const std::string path = tmp_path("crafted");
  {
    SessionWriter w(path, SessionMetadata{}, default_rig());
    for (uint64_t i = 0; i < 64; ++i) w.write(sample_at(i));
  }
  const std::string good = slurp(path);
  SECTION("an intact record of an unknown tag is skipped") {
    spit(path, good + raw_record("ZZZZ", "future stuff", 12));
    auto id = append_annotation(path, {0, 0.0, 0.01, "hold", ""});
    REQUIRE(id.ok());
    auto rs = read_session(path);
    REQUIRE(rs.ok());
    CHECK_FALSE(rs->damage);
    CHECK(rs->session.samples.size() == 64);
    CHECK(rs->session.annotations.size() == 1);
  }
  SECTION("an unknown tag with an absurd length") {
    std::string rec = raw_record("ZZZZ", "", 0xfffffff0u);
    spit(path, good + rec + good.substr(good.size() - 100));
    auto rs = read_session(path);
    REQUIRE(rs.ok());
    REQUIRE(rs->damage);
    CHECK(rs->damage->offset == good.size());
    CHECK_THAT(rs->damage->reason, Catch::Contains("unknown record") && Catch::Contains("limit"));
    CHECK(rs->session.samples.size() == 64);
  }
  SECTION("a sample chunk whose count disagrees with its length") {
    std::string payload;
    put32(payload, 3);
    payload += std::string(88 * 2, '\0');
    spit(path, good + raw_record("SMPL", payload, uint32_t(payload.size())));
    auto rs = read_session(path);
    REQUIRE(rs.ok());
    REQUIRE(rs->damage);
    CHECK(rs->damage->offset == good.size());
    CHECK_THAT(rs->damage->reason, Catch::Contains("says 3 samples"));
  }
  SECTION("a sample with an unknown status") {
    std::string payload;
    put32(payload, 1);
    std::string one(88, '\0');
    one[2] = 9;
    payload += one;
    spit(path, good + raw_record("SMPL", payload, uint32_t(payload.size())));
    auto rs = read_session(path);
    REQUIRE(rs->damage);
    CHECK_THAT(rs->damage->reason, Catch::Contains("unknown status 9"));
    CHECK(rs->session.samples.size() == 64);
  }
  SECTION("the record CRC covers the tag") {
    std::string rec = raw_record("ANRM", std::string(4, '\0'), 4);
    CHECK(le32(rec, 4) == 4);
    rec[0] = 'B';
    spit(path, good + rec);
    auto rs = read_session(path);
    REQUIRE(rs->damage);
    CHECK_THAT(rs->damage->reason, Catch::Contains("CRC mismatch"));
  }
}

TEST_CASE("a recording killed with SIGKILL loses at most its last chunk") {
  const std::string path = tmp_path("killed");
  int fds[2];
  REQUIRE(pipe(fds) == 0);
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    // Child: record the deterministic stream at 4x real time, reporting after every frame how
    // many samples it has handed to the writer and how many are in the file.
    close(fds[0]);
    try {
      SessionWriter w(path, SessionMetadata{"child", "", "", 240.0, {}}, default_rig());
      // Bounded, in case the parent failed before killing it (a parent that died makes the
      // next report raise SIGPIPE).
      for (uint64_t i = 0; i < 16 * 20000; ++i) {
        w.write(sample_at(i));
        if (i % 16 == 15) {
          const uint64_t report[2] = {w.samples_written(), w.samples_flushed()};
          if (write(fds[1], report, sizeof report) != sizeof report) _exit(3);
          std::this_thread::sleep_for(std::chrono::microseconds(1000));
        }
      }
    } catch (...) {
      _exit(2);
    }
    _exit(4);
  }
  close(fds[1]);
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  REQUIRE(kill(pid, SIGKILL) == 0);
  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  REQUIRE(WIFSIGNALED(status));
  REQUIRE(WTERMSIG(status) == SIGKILL);
  uint64_t report[2] = {0, 0}, last[2] = {0, 0};
  while (read(fds[0], report, sizeof report) == sizeof report)
    std::memcpy(last, report, sizeof last);
  close(fds[0]);
  REQUIRE(last[1] > 0);  // the child got far enough to flush chunks

  auto rs = read_session(path);
  REQUIRE(rs.ok());
  const uint64_t n = rs->session.samples.size();
  INFO("written " << last[0] << " flushed " << last[1] << " read " << n);
  CHECK(n >= last[1]);                                    // everything flushed is there
  CHECK(last[0] - std::min(n, last[0]) <= 24 * 16 + 16);  // at most one chunk (+ a frame) lost
  check_prefix(rs->session, n);
  if (rs->damage) CHECK(std::filesystem::file_size(path) - rs->damage->offset <= 12 + 4 + 88 * 400);
}
