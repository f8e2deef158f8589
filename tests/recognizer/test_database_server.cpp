// The database on a PostgreSQL server: concurrent writer processes and promoters lose and
// duplicate nothing; a server stopped mid-run loses no logged interaction; a copy SQLite ->
// PostgreSQL -> SQLite is exact. Needs the test server (BISECTOR_TEST_PG, scripts/test.sh);
// skipped, and saying so, without it.
#include <bisector/recognizer/database.h>
#include <bisector/recognizer/log_writer.h>
#include <bisector/recognizer/methods.h>

#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <functional>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <thread>

#include "db_test_support.h"

using namespace bisector;
using namespace bisector::recognizer;
namespace fs = std::filesystem;

namespace {

pipeline::FrameFeature feature(float v) { return test::uniform_feature(v); }

LoggedInteraction event(const std::string& key, int i) {
  LoggedInteraction e;
  e.label = i % 2 ? "pick_up" : "put_down";
  e.start = i, e.end = i + 1.5, e.score = 0.001 * i;
  e.source = "test", e.frame_begin = 10 * i, e.frame_end = 10 * i + 9;
  e.keyframes = {feature(0.1f), feature(0.2f)};
  e.key = key;
  return e;
}

// Runs fn in a child process; its exit status is fn's return value.
pid_t spawn(const std::function<int()>& fn) {
  const pid_t p = fork();
  if (p == 0) _exit(fn());
  return p;
}
int wait_exit(pid_t p) {
  int status = 0;
  waitpid(p, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 100 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

}  // namespace

TEST_CASE("4 writer processes x 500 events and 2 promoters: exact counts", "[database][server]") {
  const auto target = test::fresh_pg("concurrent");
  if (!target) return;
  REQUIRE(Database::open(*target).ok());  // the schema, before the children race for it
  constexpr int kWriters = 4, kEvents = 500, kPromote = 100;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<pid_t> kids;
  for (int w = 0; w < kWriters; ++w)
    kids.push_back(spawn([&, w] {
      auto db = Database::open(*target);
      if (!db.ok()) return 2;
      for (int i = 0; i < kEvents; ++i) {
        const auto e = event("w" + std::to_string(w) + "-" + std::to_string(i), i);
        auto id = db->log_interaction(e);
        if (!id.ok()) {
          std::fprintf(stderr, "writer %d: %s\n", w, id.error().to_string().c_str());
          return 3;
        }
        // Every 25th is sent again, as a writer does whose commit answer was lost.
        if (i % 25 == 0) {
          auto again = db->log_interaction(e);
          if (!again.ok() || *again != *id) return 4;
        }
      }
      return 0;
    }));
  // Two promoters race for the same kPromote entries (writer 0's first ones, by key: ids are
  // not in commit order, so "the first 100 ids" differ between two snapshots): each must end
  // up promoted exactly once.
  for (int p = 0; p < 2; ++p)
    kids.push_back(spawn([&] {
      auto db = Database::open(*target);
      if (!db.ok()) return 2;
      std::map<std::string, int64_t> wanted;
      for (int tries = 0; tries < 6000 && wanted.size() < static_cast<size_t>(kPromote); ++tries) {
        auto log = db->list_log();
        if (!log.ok()) return 3;
        for (const auto& e : *log)
          if (e.key.rfind("w0-", 0) == 0 && std::stoi(e.key.substr(3)) < kPromote) wanted[e.key] = e.id;
        usleep(5000);
      }
      if (wanted.size() < static_cast<size_t>(kPromote)) return 5;
      for (const auto& [key, id] : wanted) {
        auto c = db->promote(id, "hold");
        if (!c.ok() && c.error().message.find("already promoted") == std::string::npos) {
          std::fprintf(stderr, "promoter: %s\n", c.error().to_string().c_str());
          return 6;
        }
      }
      return 0;
    }));
  for (pid_t k : kids) CHECK(wait_exit(k) == 0);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("concurrent writers: %d events from %d processes (+%d resent) in %.2f s: %.0f events/s "
              "into PostgreSQL, with 2 promoters\n",
              kWriters * kEvents, kWriters, kWriters * kEvents / 25, secs, kWriters * kEvents / secs);

  auto db = Database::open(*target);
  REQUIRE(db.ok());
  auto log = db->list_log();
  REQUIRE(log.ok());
  CHECK(log->size() == static_cast<size_t>(kWriters * kEvents));
  std::set<std::string> keys;
  std::set<int64_t> promoted_to;
  int promoted = 0;
  for (const auto& e : *log) {
    keys.insert(e.key);
    if (e.promoted_clip) ++promoted, promoted_to.insert(*e.promoted_clip);
  }
  CHECK(keys.size() == static_cast<size_t>(kWriters * kEvents));
  for (int w = 0; w < kWriters; ++w)
    for (int i = 0; i < kEvents; i += 97) CHECK(keys.count("w" + std::to_string(w) + "-" + std::to_string(i)));
  CHECK(promoted == kPromote);
  CHECK(promoted_to.size() == static_cast<size_t>(kPromote));
  auto clips = db->clip_records("multi_pfh");
  REQUIRE(clips.ok());
  CHECK(clips->size() == static_cast<size_t>(kPromote));  // no entry promoted twice
  for (const auto& c : *clips) CHECK(promoted_to.count(c.id));
}

TEST_CASE("the server stopped mid-run: every logged interaction arrives after it restarts",
          "[database][server]") {
  const char* ctl = std::getenv("BISECTOR_TEST_PG_CTL");
  if (!ctl || !std::getenv("BISECTOR_TEST_PG")) {
    WARN("skipped: no test server (BISECTOR_TEST_PG, BISECTOR_TEST_PG_CTL; scripts/test.sh sets them)");
    return;
  }
  // A server of this test's own: stopping it disturbs no other test.
  const std::string dir = "/tmp/bisector-pg-restart-" + std::to_string(getpid());
  const std::string env = dir + ".env";
  REQUIRE(std::system((std::string(ctl) + " start " + dir + " > " + env).c_str()) == 0);
  struct Destroy {
    std::string cmd;
    ~Destroy() { (void)std::system(cmd.c_str()); }
  } destroy{std::string(ctl) + " destroy " + dir + " >/dev/null 2>&1; rm -f " + env};
  std::string uri, passfile;
  {
    std::FILE* f = std::fopen(env.c_str(), "r");
    REQUIRE(f);
    char line[512];
    while (std::fgets(line, sizeof line, f)) {
      std::string l(line);
      if (l.rfind("export BISECTOR_TEST_PG='", 0) == 0) uri = l.substr(25, l.rfind('\'') - 25);
      if (l.rfind("export PGPASSFILE='", 0) == 0) passfile = l.substr(19, l.rfind('\'') - 19);
    }
    std::fclose(f);
  }
  REQUIRE(!uri.empty());
  // This server's password is in its own pgpass (for this test; the others' is restored).
  const std::string old_passfile = std::getenv("PGPASSFILE") ? std::getenv("PGPASSFILE") : "";
  setenv("PGPASSFILE", passfile.c_str(), 1);
  struct Restore {
    std::string v;
    ~Restore() { setenv("PGPASSFILE", v.c_str(), 1); }
  } restore{old_passfile};
  REQUIRE(Database::open(uri).ok());

  LogWriterOptions o;
  o.memory_capacity = 40;  // small, so the outage spills to disk too
  o.spill_path = test::fresh_sqlite("restart-spill.db");
  o.retry_max_s = 0.3;
  constexpr int kEvents = 300;
  {
    LogWriter w(uri, o);
    for (int i = 0; i < 100; ++i) w.submit(event("r-" + std::to_string(i), i));
    REQUIRE(w.flush(30));
    REQUIRE(std::system((std::string(ctl) + " stop " + dir).c_str()) == 0);
    for (int i = 100; i < kEvents; ++i) {
      w.submit(event("r-" + std::to_string(i), i));
      usleep(500);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    const auto down = w.status();
    CHECK_FALSE(down.reachable);
    CHECK(down.pending() == static_cast<size_t>(kEvents - 100));
    CHECK(down.pending_spill > 0);  // more than the memory queue holds
    CHECK(down.failures > 0);
    REQUIRE(std::system((std::string(ctl) + " start " + dir + " >/dev/null").c_str()) == 0);
    REQUIRE(w.flush(60));
    const auto up = w.close(10);
    CHECK(up.pending() == 0);
    CHECK(up.written == static_cast<uint64_t>(kEvents));
  }
  auto db = Database::open(uri);
  REQUIRE(db.ok());
  auto log = db->list_log();
  REQUIRE(log.ok());
  std::set<std::string> keys;
  for (const auto& e : *log) keys.insert(e.key);
  CHECK(log->size() == static_cast<size_t>(kEvents));
  CHECK(keys.size() == static_cast<size_t>(kEvents));
  // Written in the order submitted (ids ascend with the event number).
  std::vector<int64_t> ids_by_event(kEvents, -1);
  for (const auto& e : *log) ids_by_event[std::stoi(e.key.substr(2))] = e.id;
  CHECK(std::is_sorted(ids_by_event.begin(), ids_by_event.end()));
}

TEST_CASE("copy SQLite -> PostgreSQL -> SQLite keeps everything", "[database][server]") {
  const auto pg = test::fresh_pg("copy");
  if (!pg) return;
  const auto a = test::fresh_sqlite("copy-a.db"), b = test::fresh_sqlite("copy-b.db");
  {
    auto db = Database::open(a);
    REQUIRE(db.ok());
    ClipRecord c;
    c.label = "hold", c.object = "box", c.session_path = "/s/1", c.session_hash = "h1";
    c.segment = 0, c.frame_begin = 3, c.frame_end = 40, c.start = 0.25, c.end = 1.0 / 3.0;
    ClipKeyframes k;
    k.method = "multi_pfh", k.method_version = 2, k.method_params = "x";
    k.indices = {0, 7}, k.times = {0.25, 0.3125}, k.frames = 38;
    k.blobs = {encode_frame_feature(feature(0.3f)), encode_frame_feature(feature(0.7f))};
    c.keyframes = {k};
    REQUIRE(db->add_session({"h1", "/s/1", "indexed", "", 0}, {c, c}).ok());
    REQUIRE(db->record_failed_session("h2", "/s/2", "truncated at byte 99").ok());
    REQUIRE(db->set_class_threshold("hold", 0.1 + 0.2).ok());
    REQUIRE(db->set_meta("index.feature_rate", "10").ok());
    auto l1 = db->log_interaction(event("k1", 1));
    REQUIRE(db->log_interaction(event("k2", 2)).ok());
    REQUIRE(l1.ok());
    REQUIRE(db->promote(*l1, "pick_up").ok());
  }
  auto src = Database::open(a);
  auto mid = Database::open(*pg);
  REQUIRE(src.ok());
  REQUIRE(mid.ok());
  auto r1 = mid->copy_from(*src);
  REQUIRE(r1.ok());
  CHECK(r1->clips == 3);
  CHECK(r1->log_entries == 2);
  auto dst = Database::open(b);
  REQUIRE(dst.ok());
  REQUIRE(dst->copy_from(*mid).ok());
  CHECK_FALSE(dst->copy_from(*mid).ok());  // not into a database that has data
  for (Database* d : {&*mid, &*dst}) {
    INFO(d->path());
    CHECK(d->sessions()->size() == 2);
    auto x = src->all_clip_records(), y = d->all_clip_records();
    REQUIRE(x.ok());
    REQUIRE(y.ok());
    REQUIRE(x->size() == y->size());
    for (size_t i = 0; i < x->size(); ++i) {
      const auto &p = (*x)[i], &q = (*y)[i];
      CHECK(p.id == q.id);
      CHECK(p.label == q.label);
      CHECK(p.end == q.end);  // doubles exact through the server's text form
      REQUIRE(p.keyframes.size() == q.keyframes.size());
      CHECK(p.keyframes[0].blobs == q.keyframes[0].blobs);
      CHECK(p.keyframes[0].times == q.keyframes[0].times);
      CHECK(p.keyframes[0].indices == q.keyframes[0].indices);
    }
    CHECK(*d->all_meta() == *src->all_meta());
    CHECK(*d->class_threshold("hold") == 0.1 + 0.2);
    auto lx = src->list_log(), ly = d->list_log();
    REQUIRE(ly->size() == 2);
    for (size_t i = 0; i < 2; ++i) {
      CHECK((*lx)[i].key == (*ly)[i].key);
      CHECK((*lx)[i].promoted_clip == (*ly)[i].promoted_clip);
      CHECK((*lx)[i].keyframes.size() == (*ly)[i].keyframes.size());
    }
    // New ids continue after the copied ones.
    auto fresh = d->log_interaction(event("k3", 3));
    REQUIRE(fresh.ok());
    CHECK(*fresh > (*lx)[0].id);
  }
}
