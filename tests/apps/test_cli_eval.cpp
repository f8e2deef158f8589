// `bisector eval` through the real binary: leave-one-out, cross-domain (--queries) and the
// object-conditioned ranking (--same-object) on a small synthetic database of two objects.
#include <bisector/viz/canvas.h>

#include <catch2/catch.hpp>

#include <filesystem>
#include <regex>

#include "cli_run.h"

using bisector::test::Run;
using bisector::test::run;
using bisector::test::slurp;
using bisector::test::tmp_path;
namespace fs = std::filesystem;

namespace {
// "pos  N clips  mAP X  top-1 A/B": the query count B.
int queries_of(const std::string& out) {
  std::smatch m;
  REQUIRE(std::regex_search(out, m, std::regex(R"(top-1 \d+/(\d+))")));
  return std::stoi(m[1]);
}
}  // namespace

TEST_CASE("bisector eval: leave-one-out, --queries and --same-object") {
  const std::string dir = tmp_path("cli_eval", "");
  fs::remove_all(dir);
  fs::create_directories(dir);
  // The dataset's first 30 clips: the large bin's 19 and 11 of the small bin's.
  REQUIRE(run("synth --out " + dir + "/sessions --clips 30 --rate 30 --seed 5").code == 0);
  Run r = run("index " + dir + "/sessions -o " + dir + "/all.db --rate 5 --methods pos");
  INFO(r.out);
  REQUIRE(r.code == 0);

  // A bisector built without Cairo computes the same numbers without the plots.
  const bool draws = bisector::viz::drawing_available().ok();
  const std::string plots = draws ? "" : " --no-plots";
  r = run("eval --db " + dir + "/all.db --out " + dir + "/loo" + plots);
  INFO(r.out);
  REQUIRE(r.code == 0);
  CHECK(fs::exists(dir + "/loo/pr.png") == draws);
  const int loo_queries = queries_of(r.out);
  CHECK(loo_queries > 10);
  r = run("eval --db " + dir + "/all.db --out " + dir + "/loo-same --same-object" + plots);
  INFO(r.out);
  REQUIRE(r.code == 0);
  // A query with no clip of its class and object left is not a query: never more of them.
  CHECK(queries_of(r.out) <= loo_queries);
  CHECK_THAT(slurp(dir + "/loo-same/summary.md"), Catch::Contains("Only clips of the query's object are ranked"));
  CHECK_THAT(slurp(dir + "/loo/summary.md"), !Catch::Contains("Only clips of the query's object"));

  // Cross-domain against itself: every query finds itself first (distance 0), so top-1 is
  // every query, with or without --same-object (its own object).
  for (const std::string flag : {"", " --same-object"}) {
    r = run("eval --db " + dir + "/all.db --queries " + dir + "/all.db --out " + dir + "/cross" +
            flag + plots);
    INFO(r.out);
    REQUIRE(r.code == 0);
    std::smatch m;
    REQUIRE(std::regex_search(r.out, m, std::regex(R"(top-1 (\d+)/(\d+))")));
    CHECK(m[1] == m[2]);
  }
  CHECK_THAT(run("eval --help").out, Catch::Contains("--same-object"));
  if (!draws) {
    r = run("eval --db " + dir + "/all.db --out " + dir + "/noplots");
    CHECK(r.code == 1);
    CHECK_THAT(r.out, Catch::Contains("BISECTOR_WITH_CAIRO=OFF") && Catch::Contains("--no-plots"));
  }
}
