// `bisector db reject ID [--reason TEXT]`, then `db list-log [--state S]`, `db info` and
// `bisector info` on what it wrote: on a file and, with BISECTOR_TEST_PG, on a server. The log
// entries are written through the library (what `bisector live` logs is its own test's).
#include <bisector/recognizer/database.h>

#include <catch2/catch.hpp>

#include <regex>

#include "../recognizer/db_test_support.h"
#include "cli_run.h"

using namespace bisector;
using namespace bisector::recognizer;
using test::Run;
using test::run;

namespace {

// The list-log line of entry `id` (empty if none).
std::string line_of(const std::string& out, int64_t id) {
  const std::string want = std::to_string(id) + "  ";
  size_t p = 0;
  while (p < out.size()) {
    const size_t e = out.find('\n', p);
    std::string line = out.substr(p, e == std::string::npos ? std::string::npos : e - p);
    const size_t first = line.find_first_not_of(' ');
    if (first != std::string::npos && line.compare(first, want.size(), want) == 0) return line;
    if (e == std::string::npos) break;
    p = e + 1;
  }
  return {};
}

}  // namespace

TEST_CASE("db reject marks an entry; list-log and info show it", "[database]") {
  const Run help = run("db reject --help");
  CHECK(help.code == 0);
  CHECK(help.out.find("--reason") != std::string::npos);
  CHECK(help.out.find("stays in the log") != std::string::npos);

  for (const std::string& db : test::fresh_targets("cli_reject")) {
    INFO(db);
    std::vector<int64_t> id;
    {
      auto d = Database::open(db);
      REQUIRE(d.ok());
      for (const char* label : {"pick_up", "hold", "put_down"}) {
        LoggedInteraction e;
        e.label = label, e.start = 1.0 + id.size(), e.end = e.start + 1, e.score = 0.01;
        e.source = "replay:x.bsn";
        e.keyframes = {test::uniform_feature(0.2f)};
        id.push_back(*d->log_interaction(e));
      }
    }
    const std::string on = " --db '" + db + "'";
    const std::string a = std::to_string(id[0]), b = std::to_string(id[1]);
    Run r = run("db reject " + b + " --reason 'no contact, the hand passed by'" + on);
    INFO(r.out);
    REQUIRE(r.code == 0);
    CHECK(r.out.find("logged interaction " + b + " rejected: no contact") != std::string::npos);
    REQUIRE(run("db promote " + a + " --class pick_up" + on).code == 0);

    // Refusals: each names the id, and changes nothing.
    r = run("db reject " + b + on);
    CHECK(r.code != 0);
    CHECK(r.out.find("logged interaction " + b) != std::string::npos);
    CHECK(r.out.find("already rejected") != std::string::npos);
    r = run("db reject " + a + on);
    CHECK(r.code != 0);
    CHECK(r.out.find("already promoted") != std::string::npos);
    r = run("db reject 999" + on);
    CHECK(r.code != 0);
    CHECK(r.out.find("no logged interaction with id 999") != std::string::npos);
    r = run("db promote " + b + " --class hold" + on);
    CHECK(r.code != 0);
    CHECK(r.out.find("cannot be promoted") != std::string::npos);

    r = run("db list-log" + on);
    REQUIRE(r.code == 0);
    CHECK(line_of(r.out, id[0]).find(" promoted ") != std::string::npos);
    const std::string rejected = line_of(r.out, id[1]);
    CHECK(rejected.find(" rejected ") != std::string::npos);
    CHECK(rejected.find("(rejected: no contact, the hand passed by)") != std::string::npos);
    CHECK(line_of(r.out, id[2]).find(" logged ") != std::string::npos);

    r = run("db list-log --state rejected" + on);
    REQUIRE(r.code == 0);
    CHECK_FALSE(line_of(r.out, id[1]).empty());
    CHECK(line_of(r.out, id[0]).empty());
    CHECK(line_of(r.out, id[2]).empty());
    r = run("db list-log --state logged" + on);
    CHECK_FALSE(line_of(r.out, id[2]).empty());
    CHECK(line_of(r.out, id[1]).empty());
    CHECK(run("db list-log --state deleted" + on).code != 0);

    r = run("db info" + on);
    REQUIRE(r.code == 0);
    CHECK(r.out.find("3 logged interactions (1 promoted, 1 rejected)") != std::string::npos);
    if (!Database::is_server_target(db)) {
      r = run("info " + db);
      INFO(r.out);
      REQUIRE(r.code == 0);
      CHECK(r.out.find("3 logged interactions: 1 awaiting review, 1 promoted, 1 rejected") !=
            std::string::npos);
      r = run("info --json " + db);
      REQUIRE(r.code == 0);
      CHECK(std::regex_search(r.out, std::regex(R"re("log_rejected"\s*:\s*1\b)re")));
    }
  }
}
