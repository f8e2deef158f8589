// The command line on a PostgreSQL server, as on a file: `index -o URI`, `live --db URI`
// logging its events, `db info|list-log|promote|copy` with URIs, the same answers as SQLite.
// Needs the test server (BISECTOR_TEST_PG; scripts/test.sh starts one); skipped without it.
#include <catch2/catch.hpp>

#include <filesystem>
#include <regex>

#include "../recognizer/db_test_support.h"
#include "cli_run.h"

using namespace bisector;
using test::Run;
using test::run;
namespace fs = std::filesystem;

namespace {
// `db info`'s lines after the first (which names the database and its engine).
std::string info_body(const std::string& out) { return out.substr(out.find('\n') + 1); }
int log_lines(const std::string& list_log_out) {
  int n = 0;
  for (size_t p = list_log_out.find('\n'); p != std::string::npos; p = list_log_out.find('\n', p + 1))
    ++n;
  return n - 1;  // the header
}
}  // namespace

TEST_CASE("index, live, list-log, promote and copy with a postgresql:// database", "[server]") {
  const auto pg = test::fresh_pg("cli");
  if (!pg) return;
  const std::string dir = test::tmp_path("cli_pg_", "clips");
  const std::string file = test::fresh_sqlite("cli_pg_index.db");
  fs::remove_all(dir);
  Run r = run("synth --out " + dir + " --clips 4 --rate 30 --seed 5");
  REQUIRE(r.code == 0);
  for (const std::string& db : {*pg, file}) {
    r = run("index " + dir + " -o '" + db + "' --methods multi_pfh,pos --rate 10 --threads 1");
    INFO(r.out);
    REQUIRE(r.code == 0);
  }
  const Run ip = run("db info --db '" + *pg + "'"), is = run("db info --db " + file);
  REQUIRE(ip.code == 0);
  CHECK(ip.out.find("PostgreSQL, schema") != std::string::npos);
  CHECK(info_body(ip.out) == info_body(is.out));  // same clips, rate, thresholds

  std::string session;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename() == "clip_001.bsn") session = e.path().string();  // a pick-up
  REQUIRE(!session.empty());
  int events[2] = {0, 0};
  for (int i = 0; i < 2; ++i) {
    const std::string db = i == 0 ? *pg : file;
    r = run("live --source 'replay:" + session + "?factor=0' --object '*' --db '" + db + "'");
    INFO(r.out);
    REQUIRE(r.code == 0);
    const Run l = run("db list-log --db '" + db + "'");
    REQUIRE(l.code == 0);
    events[i] = l.out.find("is empty") != std::string::npos ? 0 : log_lines(l.out);
  }
  CHECK(events[0] == events[1]);  // the same events logged on either engine
  REQUIRE(events[0] > 0);
  r = run("db promote 1 --class hold --db '" + *pg + "'");
  INFO(r.out);
  CHECK(r.code == 0);
  r = run("db promote 1 --class hold --db '" + *pg + "'");
  CHECK(r.code != 0);
  CHECK(r.out.find("already promoted") != std::string::npos);

  const std::string back = test::fresh_sqlite("cli_pg_back.db");
  r = run("db copy '" + *pg + "' " + back);
  INFO(r.out);
  REQUIRE(r.code == 0);
  CHECK(info_body(run("db info --db " + back).out) == info_body(run("db info --db '" + *pg + "'").out));
}

TEST_CASE("parts indexed apart merge straight into PostgreSQL, equal to one machine's index",
          "[server]") {
  const auto pg = test::fresh_pg("merge");
  if (!pg) return;
  const std::string dir = test::tmp_path("cli_pg_", "merge");
  fs::remove_all(dir);
  fs::create_directories(dir);
  REQUIRE(run("synth --out " + dir + "/sessions --clips 4 --rate 30 --seed 3").code == 0);
  const std::string opts = " --methods multi_pfh,pos --rate 5 --threads 1";
  Run r = run("index " + dir + "/sessions -o " + dir + "/single.db" + opts);
  REQUIRE(r.code == 0);
  for (const std::string part : {"0", "1"}) {
    r = run("index " + dir + "/sessions --shard " + part + "/2 -o " + dir + "/p" + part + ".db" + opts);
    INFO(r.out);
    REQUIRE(r.code == 0);
  }
  r = run("db merge " + dir + "/p0.db " + dir + "/p1.db -o '" + *pg + "'");
  INFO(r.out);
  REQUIRE(r.code == 0);
  r = run("db diff " + dir + "/single.db '" + *pg + "'");
  INFO(r.out);
  CHECK(r.code == 0);  // same sessions, clips (ids too), key-frames and meta
}
