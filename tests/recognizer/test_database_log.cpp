// The interaction log's verdicts: rejecting a logged interaction (recorded, never deleted; one
// verdict per entry, errors naming the id), listing by state, the counts of info(), copying the
// rejection, and a schema 2 database (before rejections) migrated on open. Against SQLite and,
// when BISECTOR_TEST_PG is set, PostgreSQL.
#include <bisector/recognizer/database.h>

#include <sqlite3.h>
#include <catch2/catch.hpp>

#include <cstdlib>
#include <fstream>

#include "db_test_support.h"

using namespace bisector;
using namespace bisector::recognizer;

namespace {

LoggedInteraction entry(const std::string& label, double start) {
  LoggedInteraction e;
  e.label = label, e.start = start, e.end = start + 1.5, e.score = 0.02, e.best_clip = 1;
  e.source = "replay:x.session", e.frame_begin = 30, e.frame_end = 75;
  e.keyframes = {test::uniform_feature(0.1f), test::uniform_feature(0.4f)};
  return e;
}

std::vector<int64_t> ids(const Result<std::vector<LoggedInteraction>>& log) {
  REQUIRE(log.ok());
  std::vector<int64_t> out;
  for (const auto& e : *log) out.push_back(e.id);
  return out;
}

std::string message(const Status& s) {
  REQUIRE_FALSE(s.ok());
  return s.error().message;
}

// Runs an SQL script on the database directly (below bisector's API), as another program would.
void run_sql(const std::string& target, const std::string& script) {
  if (Database::is_server_target(target)) {
    const std::string file = test::fresh_sqlite("run_sql.sql");
    std::ofstream(file) << script;
    const std::string cmd = "psql -q -v ON_ERROR_STOP=1 '" + target + "' -f '" + file + "' >/dev/null";
    REQUIRE(std::system(cmd.c_str()) == 0);
    return;
  }
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(target.c_str(), &db) == SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(db, script.c_str(), nullptr, nullptr, &err);
  INFO((err ? err : ""));
  sqlite3_free(err);
  sqlite3_close(db);
  REQUIRE(rc == SQLITE_OK);
}

}  // namespace

TEST_CASE("rejecting a logged interaction records it and keeps the entry", "[database]") {
 for (const auto& path : test::fresh_targets("reject")) {
  INFO(path);
  auto db = Database::open(path);
  REQUIRE(db.ok());
  const int64_t a = *db->log_interaction(entry("pick_up", 1.0));
  const int64_t b = *db->log_interaction(entry("hold", 3.0));
  const int64_t c = *db->log_interaction(entry("put_down", 5.0));
  REQUIRE(db->reject_logged(b, "no contact, the hand passed by").ok());
  REQUIRE(db->reject_logged(c).ok());  // no reason given
  REQUIRE(db->promote(a, "pick_up").ok());

  auto log = db->list_log();
  REQUIRE(log.ok());
  REQUIRE(log->size() == 3);  // nothing deleted
  const auto& eb = (*log)[1];
  CHECK(eb.id == b);
  CHECK(log_state(eb) == LogState::rejected);
  CHECK(eb.reject_reason == "no contact, the hand passed by");
  REQUIRE(eb.rejected_at.has_value());
  CHECK(*eb.rejected_at >= eb.created_at);
  CHECK(eb.label == "hold");  // the entry as it was logged
  CHECK(eb.keyframes.size() == 2);
  CHECK_FALSE(eb.promoted_clip.has_value());
  CHECK(log_state((*log)[0]) == LogState::rejected);
  CHECK((*log)[0].reject_reason.empty());
  CHECK(log_state((*log)[2]) == LogState::promoted);

  CHECK(ids(db->list_log(0, LogState::rejected)) == std::vector<int64_t>{c, b});
  CHECK(ids(db->list_log(0, LogState::promoted)) == std::vector<int64_t>{a});
  CHECK(ids(db->list_log(1, LogState::rejected)) == std::vector<int64_t>{c});
  const int64_t d = *db->log_interaction(entry("hold", 7.0));
  CHECK(ids(db->list_log(0, LogState::logged)) == std::vector<int64_t>{d});

  auto info = db->info();
  REQUIRE(info.ok());
  CHECK(info->log_entries == 4);
  CHECK(info->log_rejected == 2);
  CHECK(info->log_promoted == 1);

  {  // One verdict per entry; every refusal names the id and changes nothing.
    const std::string sb = std::to_string(b), sa = std::to_string(a);
    CHECK_THAT(message(db->reject_logged(999)), Catch::Contains("no logged interaction with id 999"));
    CHECK_THAT(message(db->reject_logged(b, "again")),
               Catch::Contains("logged interaction " + sb) && Catch::Contains("already rejected") &&
                   Catch::Contains("no contact"));
    CHECK_THAT(message(db->reject_logged(a)),
               Catch::Contains("logged interaction " + sa) && Catch::Contains("already promoted"));
    auto p = db->promote(b, "hold");
    REQUIRE_FALSE(p.ok());
    CHECK_THAT(p.error().message, Catch::Contains("logged interaction " + sb) &&
                                      Catch::Contains("cannot be promoted") &&
                                      Catch::Contains("already rejected"));
    CHECK(db->list_log(0, LogState::rejected)->at(1).reject_reason == "no contact, the hand passed by");
    CHECK(db->info()->clip_count == 1);  // the refused promotion added no clip
  }
  {  // A copy keeps the rejections, between the engines too.
    const std::string to = test::fresh_sqlite("reject-copy.db");
    auto dst = Database::open(to);
    REQUIRE(dst.ok());
    REQUIRE(dst->copy_from(*db).ok());
    auto copied = dst->list_log(0, LogState::rejected);
    REQUIRE(ids(copied) == std::vector<int64_t>{c, b});
    CHECK((*copied)[1].reject_reason == "no contact, the hand passed by");
    CHECK((*copied)[1].rejected_at == db->list_log(0, LogState::rejected)->at(1).rejected_at);
    CHECK(dst->info()->log_rejected == 2);
  }
 }
}

TEST_CASE("log states by name", "[database]") {
  for (LogState s : {LogState::logged, LogState::promoted, LogState::rejected})
    CHECK(parse_log_state(to_string(s)) == s);
  CHECK_FALSE(parse_log_state("deleted").has_value());
  CHECK_FALSE(parse_log_state("").has_value());
}

TEST_CASE("a schema 2 database (before rejections) is migrated on open", "[database]") {
 for (const auto& path : test::fresh_targets("schema2")) {
  INFO(path);
  int64_t a = 0, b = 0;
  {
    auto db = Database::open(path);
    REQUIRE(db.ok());
    a = *db->log_interaction(entry("pick_up", 1.0));
    b = *db->log_interaction(entry("hold", 3.0));
    REQUIRE(db->promote(a, "pick_up").ok());
  }
  // Back to what schema 2 wrote: the same tables without the rejection's columns.
  const bool sqlite = !Database::is_server_target(path);
  run_sql(path, std::string("ALTER TABLE interaction_log DROP COLUMN rejected_at;\n"
                            "ALTER TABLE interaction_log DROP COLUMN reject_reason;\n"
                            "UPDATE meta SET value = '2' WHERE key = 'schema_version';\n") +
                    (sqlite ? "PRAGMA user_version = 2;\n" : ""));
  // Describing it refuses (read-only: no migration), and says how to migrate.
  auto ro = Database::open_read_only(path);
  REQUIRE_FALSE(ro.ok());
  CHECK_THAT(ro.error().message, Catch::Contains("schema version 2 is older"));

  auto db = Database::open(path);
  REQUIRE(db.ok());
  CHECK(db->schema_version() == 3);
  auto log = db->list_log();
  REQUIRE(log.ok());
  REQUIRE(log->size() == 2);
  CHECK(log_state((*log)[0]) == LogState::logged);
  CHECK(log_state((*log)[1]) == LogState::promoted);
  REQUIRE(db->reject_logged(b, "a shadow").ok());
  CHECK(db->list_log(0, LogState::rejected)->at(0).reject_reason == "a shadow");
  CHECK(db->info()->log_rejected == 1);
  CHECK(*db->meta("schema_version") == "3");
  CHECK(*db->integrity_check() == "ok");
  auto again = Database::open_read_only(path);  // now current
  REQUIRE(again.ok());
  CHECK(again->schema_version() == 3);
 }
}
