// `bisector index --shard I/N`, `bisector db merge` and `bisector db diff` through the real
// binary: two parts merged are the single index; bad part numbers and missing parts are errors
// that say what is wrong and name the file.
#include <catch2/catch.hpp>

#include <filesystem>

#include "cli_run.h"

using bisector::test::Run;
using bisector::test::run;
using bisector::test::tmp_path;
namespace fs = std::filesystem;

TEST_CASE("bisector index --shard, db merge and db diff") {
  const std::string dir = tmp_path("cli_shard", "");
  fs::remove_all(dir);
  fs::create_directories(dir);
  REQUIRE(run("synth --out " + dir + "/sessions --clips 4 --rate 30 --seed 3").code == 0);
  const std::string opts = " --rate 2 --methods pos,rela_dis";  // cheap: the plumbing is tested
  Run r = run("index " + dir + "/sessions -o " + dir + "/single.db" + opts);
  INFO(r.out);
  REQUIRE(r.code == 0);
  for (const char* part : {"0", "1"}) {
    r = run("index " + dir + "/sessions --shard " + part + "/2 -o " + dir + "/p" + part + ".db" +
            opts);
    INFO(r.out);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.out, Catch::Contains("part " + std::string(part) + "/2: "));
  }
  r = run("db merge " + dir + "/p1.db " + dir + "/p0.db -o " + dir + "/merged.db");
  INFO(r.out);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("2 parts: 4 sessions (0 failed), 4 clips"));
  r = run("db diff " + dir + "/single.db " + dir + "/merged.db");
  INFO(r.out);
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("hold the same"));

  r = run("db diff " + dir + "/single.db " + dir + "/p0.db");
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains("only in " + dir + "/single.db"));
  r = run("db merge " + dir + "/p0.db -o " + dir + "/half.db");
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains("p0.db: ") && Catch::Contains("1/2 are not given"));
  CHECK_FALSE(fs::exists(dir + "/half.db"));
  r = run("db merge " + dir + "/p0.db " + dir + "/nope.db -o " + dir + "/x.db");
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains("nope.db: no such database"));
  r = run("index " + dir + "/sessions --shard 2/2 -o " + dir + "/bad.db");
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains("parts are numbered 0 to 1"));
  CHECK_FALSE(fs::exists(dir + "/bad.db"));
  CHECK_THAT(run("db merge --help").out, Catch::Contains("postgresql://"));
  CHECK_THAT(run("index --help").out, Catch::Contains("--shard"));
}
