// The interaction database: round trips, thresholds, the log and promotion, migrations on
// reopen, a writer killed mid-transaction, and a reader in another process while one writes.
#include <bisector/recognizer/database.h>
#include <bisector/recognizer/methods.h>

#include <catch2/catch.hpp>

#include "db_test_support.h"

#include <sys/wait.h>
#include <unistd.h>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <random>

using namespace bisector;
using namespace bisector::recognizer;
namespace fs = std::filesystem;

namespace {
using test::fresh_sqlite;
using test::fresh_targets;
std::string fresh_db(const std::string& name) { return fresh_sqlite(name); }

pipeline::FrameFeature feature(float v) { return test::uniform_feature(v); }

ClipRecord clip(const std::string& label, const std::string& hash, int segment) {
  ClipRecord c;
  c.label = label, c.object = "box", c.session_path = "/data/" + hash, c.session_hash = hash;
  c.segment = segment, c.frame_begin = 10 * segment, c.frame_end = 10 * segment + 9;
  c.start = segment, c.end = segment + 0.9;
  ClipKeyframes k;
  k.method = "multi_pfh", k.method_version = 1, k.method_params = "p";
  k.indices = {0, 4, 9}, k.times = {0.0, 0.4, 0.9}, k.frames = 10, k.skipped_invalid = 1;
  for (float v : {0.1f, 0.2f, 0.3f}) k.blobs.push_back(encode_frame_feature(feature(v)));
  c.keyframes.push_back(k);
  ClipKeyframes p = k;
  p.method = "pos";
  p.blobs = {std::vector<uint8_t>{1, 2, 3}};
  c.keyframes.push_back(p);
  return c;
}

int count_clips(Database& db) {
  auto r = db.clip_records("multi_pfh");
  REQUIRE(r.ok());
  return static_cast<int>(r->size());
}
}  // namespace

TEST_CASE("clips, sessions and thresholds round-trip", "[database]") {
 for (const auto& path : fresh_targets("roundtrip")) {
  INFO(path);
  {
    auto db = Database::open(path);
    REQUIRE(db.ok());
    CHECK(db->schema_version() == kSchemaVersion);
    auto ids = db->add_session({"h1", "/data/h1", "indexed", "", 0},
                               {clip("pick_up", "h1", 0), clip("hold", "h1", 1)});
    REQUIRE(ids.ok());
    CHECK(ids->size() == 2);
    REQUIRE(db->set_class_threshold("pick_up", 0.0125).ok());
  }
  auto db = Database::open(path);  // reopen: no migration needed, data there
  REQUIRE(db.ok());
  auto s = db->session("h1");
  REQUIRE(s.ok());
  REQUIRE(s->has_value());
  CHECK((*s)->clips == 2);
  CHECK_FALSE(db->session("nope")->has_value());
  auto recs = db->clip_records("multi_pfh");
  REQUIRE(recs.ok());
  REQUIRE(recs->size() == 2);
  CHECK((*recs)[1].label == "hold");
  CHECK((*recs)[1].keyframes[0].indices == std::vector<int>{0, 4, 9});
  CHECK((*recs)[1].keyframes[0].skipped_invalid == 1);
  auto clips = db->clips_for_method();
  REQUIRE(clips.ok());
  REQUIRE(clips->size() == 2);
  CHECK((*clips)[0].keyframes.size() == 3);
  CHECK((*clips)[0].keyframes[2].V[1][0] == Approx(0.3f));
  CHECK((*clips)[0].keyframe_times == std::vector<double>{0.0, 0.4, 0.9});
  CHECK(db->clip_records("pos")->size() == 2);
  CHECK_FALSE(db->clips_for_method("pos").ok());  // not an IBS method
  CHECK(*db->class_threshold("pick_up") == 0.0125);
  CHECK_FALSE(db->class_threshold("hold")->has_value());
  CHECK(db->class_thresholds()->size() == 1);
  REQUIRE(db->record_failed_session("h0", "/data/a0", "truncated").ok());
  auto sessions = db->sessions();
  REQUIRE(sessions.ok());
  REQUIRE(sessions->size() == 2);
  CHECK((*sessions)[0].path == "/data/a0");  // by path
  CHECK((*sessions)[0].status == "failed");
  CHECK((*sessions)[1].clips == 2);
  auto all = db->all_clip_records();
  REQUIRE(all.ok());
  REQUIRE(all->size() == 2);
  REQUIRE((*all)[0].keyframes.size() == 2);  // both methods of the clip, by name
  CHECK((*all)[0].keyframes[0].method == "multi_pfh");
  CHECK((*all)[0].keyframes[1].method == "pos");
  CHECK((*all)[1].id > (*all)[0].id);
  auto meta = db->all_meta();
  REQUIRE(meta.ok());
  CHECK(std::stod(meta->at("threshold.pick_up")) == 0.0125);
  CHECK(meta->count("schema_version") == 0);
  // Re-adding the same session replaces its clips.
  REQUIRE(db->add_session({"h1", "/data/h1", "indexed", "", 0}, {clip("pick_up", "h1", 0)}).ok());
  CHECK(count_clips(*db) == 1);
  auto info = db->info();
  REQUIRE(info.ok());
  CHECK(info->clips["multi_pfh"]["pick_up"] == 1);
  CHECK(info->sessions_indexed == 1);
  CHECK(*db->integrity_check() == "ok");
 }
}

TEST_CASE("interaction log and promotion", "[database]") {
 for (const auto& path : fresh_targets("log")) {
  INFO(path);
  auto db = Database::open(path);
  REQUIRE(db.ok());
  LoggedInteraction e;
  e.label = "pick_up", e.start = 1.0, e.end = 2.5, e.score = 0.01, e.best_clip = 7;
  e.source = "replay:x.session", e.frame_begin = 30, e.frame_end = 75;
  e.keyframes = {feature(0.1f), feature(0.5f)};
  auto id = db->log_interaction(e);
  REQUIRE(id.ok());
  auto log = db->list_log();
  REQUIRE(log.ok());
  REQUIRE(log->size() == 1);
  CHECK((*log)[0].label == "pick_up");
  CHECK((*log)[0].best_clip == 7);
  CHECK((*log)[0].keyframes.size() == 2);
  CHECK_FALSE((*log)[0].promoted_clip.has_value());
  CHECK((*log)[0].created_at > 1e9);
  auto clip_id = db->promote(*id, "put_down");
  REQUIRE(clip_id.ok());
  auto clips = db->clips_for_method("multi_pfh");
  REQUIRE(clips.ok());
  REQUIRE(clips->size() == 1);
  CHECK((*clips)[0].id == *clip_id);
  CHECK((*clips)[0].label == "put_down");
  CHECK((*clips)[0].keyframes[1].V[0][0] == Approx(0.5f));
  CHECK(db->list_log()->at(0).promoted_clip == *clip_id);
  auto again = db->promote(*id, "put_down");
  REQUIRE_FALSE(again.ok());
  CHECK(again.error().message.find("already promoted") != std::string::npos);
  CHECK_FALSE(db->promote(999, "hold").ok());
  // The same key logged again (a retry whose first commit landed) is the same entry.
  e.key = "retry-key-1";
  auto first = db->log_interaction(e), second = db->log_interaction(e);
  REQUIRE(first.ok());
  REQUIRE(second.ok());
  CHECK(*first == *second);
  CHECK(db->list_log()->size() == 2);
  CHECK(db->list_log()->at(0).key == "retry-key-1");
  CHECK(db->list_log()->at(1).key.size() == 32);  // made by the database
 }
}

TEST_CASE("a file that is not a database is a clear error", "[database]") {
  const auto path = fresh_db("garbage.db");
  {
    FILE* f = std::fopen(path.c_str(), "wb");
    std::fputs("this is not an sqlite file, just text that is long enough to have a header", f);
    std::fclose(f);
  }
  auto db = Database::open(path);
  REQUIRE_FALSE(db.ok());
  CHECK(db.error().where == path);
}

TEST_CASE("a killed writer leaves a consistent database; a reader runs meanwhile", "[database]") {
 for (const auto& path : fresh_targets("killed")) {
  INFO(path);
  REQUIRE(Database::open(path).ok());  // create the schema before forking
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    auto db = Database::open(path);
    if (!db.ok()) _exit(2);
    for (int i = 0;; ++i) {
      const std::string h = "s" + std::to_string(i);
      // Two clips per session, one transaction: a half-written session must never show.
      if (!db->add_session({h, "/x/" + h, "indexed", "", 0},
                           {clip("hold", h, 0), clip("hold", h, 1)})
               .ok())
        _exit(3);
    }
  }
  // Reader in this process while the child writes: counts only grow and are always even.
  auto reader = Database::open(path);
  REQUIRE(reader.ok());
  int last = 0, reads = 0;
  for (int tries = 0; tries < 2000 && last < 40; ++tries) {
    const int n = count_clips(*reader);
    CHECK(n % 2 == 0);
    CHECK(n >= last);
    last = n;
    ++reads;
    usleep(2000);
  }
  REQUIRE(last >= 40);
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  CHECK(WIFSIGNALED(status));
  auto db = Database::open(path);
  REQUIRE(db.ok());
  CHECK(*db->integrity_check() == "ok");
  const int n = count_clips(*db);
  CHECK(n >= last);
  CHECK(n % 2 == 0);
  auto info = db->info();
  REQUIRE(info.ok());
  CHECK(info->sessions_indexed * 2 == n);
  CHECK(reads > 1);
 }
}

TEST_CASE("a server URI: unreachable is a prompt error that never shows the password",
          "[database]") {
  CHECK(Database::is_server_target("postgresql://u@h/db"));
  CHECK(Database::is_server_target("postgres://"));
  CHECK_FALSE(Database::is_server_target("/data/postgresql.db"));
  for (const std::string uri : {"postgresql://bisector:hunter2@127.0.0.1:1/x",
                                "postgresql://bisector@127.0.0.1:1/x?password=hunter2&sslmode=disable"}) {
    INFO(uri);
    const auto t0 = std::chrono::steady_clock::now();
    auto db = Database::open(uri);
    REQUIRE_FALSE(db.ok());
    CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(15));
    const std::string msg = db.error().to_string();
    CHECK(msg.find("hunter2") == std::string::npos);
    CHECK(msg.find("***") != std::string::npos);  // the URI is named, its password replaced
    CHECK(msg.find("127.0.0.1") != std::string::npos);
  }
}

TEST_CASE("file content hash", "[database]") {
  const auto path = fresh_db("hash.bin");
  {
    FILE* f = std::fopen(path.c_str(), "wb");
    std::fputs("abc", f);
    std::fclose(f);
  }
  auto h = file_content_hash(path);
  REQUIRE(h.ok());
  CHECK(*h == "e16801510db89efd");  // FNV-1a 64 of "abc"
  CHECK_FALSE(file_content_hash(path + ".missing").ok());
}
