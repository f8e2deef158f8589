// LogWriter: nothing lost while the database cannot be opened (memory, then the spill file),
// order kept, a spill left by an earlier run written first, no duplicate on a resend.
#include <bisector/recognizer/log_writer.h>
#include <bisector/recognizer/methods.h>

#include <catch2/catch.hpp>

#include <filesystem>
#include <thread>

#include "db_test_support.h"
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::recognizer;
namespace fs = std::filesystem;

namespace {
LoggedInteraction event(int i) {
  LoggedInteraction e;
  e.label = "hold", e.start = i, e.end = i + 1, e.score = 0.5, e.source = "t";
  e.key = "e" + std::to_string(i);
  return e;
}
std::vector<int> event_numbers(Database& db) {
  std::vector<int> out;
  auto log = db.list_log();
  REQUIRE(log.ok());
  for (auto it = log->rbegin(); it != log->rend(); ++it) out.push_back(std::stoi(it->key.substr(1)));
  return out;
}
// A target whose folder does not exist yet (so it cannot be opened), and a writer's options.
std::string unopenable(const std::string& name) {
  const fs::path dir = fs::path(BISECTOR_TEST_TMP) / name;
  fs::remove_all(dir);
  return (dir / "interactions.db").string();
}
LogWriterOptions options(const std::string& name, size_t capacity) {
  LogWriterOptions o;
  o.memory_capacity = capacity;
  o.spill_path = test::fresh_sqlite(name + "-spill.db");
  o.retry_max_s = 0.05;
  return o;
}
std::vector<int> iota(int a, int b) {
  std::vector<int> v;
  for (int i = a; i < b; ++i) v.push_back(i);
  return v;
}
}  // namespace

TEST_CASE("an unopenable database: entries wait in memory, then spill, then all arrive in order",
          "[log_writer]") {
  const std::string target = unopenable("logw-late");
  LogWriter w(target, options("logw-late", 10));
  for (int i = 0; i < 35; ++i) w.submit(event(i));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  auto st = w.status();
  CHECK_FALSE(st.reachable);
  CHECK(st.pending_memory == 0);  // the full queue went to the spill with the rest, in order
  CHECK(st.pending_spill == 35);
  CHECK(st.failures > 0);
  CHECK(st.last_error.find(target) != std::string::npos);  // the error names the database
  CHECK_FALSE(w.flush(0.1));
  fs::create_directories(fs::path(target).parent_path());  // the database becomes reachable
  REQUIRE(w.flush(20));
  for (int i = 35; i < 40; ++i) w.submit(event(i));
  const auto done = w.close(10);
  CHECK(done.pending() == 0);
  CHECK(done.written == 40);
  CHECK(done.spilled == 35);
  auto db = Database::open(target);
  REQUIRE(db.ok());
  CHECK(event_numbers(*db) == iota(0, 40));
}

TEST_CASE("closing while the database is unreachable keeps the rest in the spill for the next run",
          "[log_writer]") {
  const std::string target = unopenable("logw-next");
  const auto o = options("logw-next", 8);
  {
    LogWriter w(target, o);
    for (int i = 0; i < 20; ++i) w.submit(event(i));
    const auto st = w.close(0.3);
    CHECK(st.pending_memory == 0);  // moved to the spill
    CHECK(st.pending_spill == 20);
    CHECK(st.written == 0);
  }
  fs::create_directories(fs::path(target).parent_path());
  {
    LogWriter w(target, o);
    CHECK(w.status().pending_spill == 20);
    w.submit(event(20));  // newer than the spill's: written after them
    REQUIRE(w.flush(20));
    CHECK(w.close(5).written == 21);
  }
  auto db = Database::open(target);
  REQUIRE(db.ok());
  CHECK(event_numbers(*db) == iota(0, 21));
  {
    LogWriter w(target, o);  // the spill is drained: nothing is written twice
    CHECK(w.status().pending_spill == 0);
    w.submit(event(3));  // a resend of a logged key
    REQUIRE(w.flush(20));
  }
  CHECK(event_numbers(*db) == iota(0, 21));
}

TEST_CASE("default spill paths", "[log_writer]") {
  CHECK(default_spill_path("/data/interactions.db") == "/data/interactions.db-spill.db");
  const auto a = default_spill_path("postgresql://lab@host/a"),
             b = default_spill_path("postgresql://lab@host/b");
  CHECK(a != b);
  CHECK(a.find("bisector/log-spill-") != std::string::npos);
}
