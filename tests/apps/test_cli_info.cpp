// `bisector info` on an interaction database (made by `bisector synth` + `bisector index`
// through the real binary), and on files that are neither a session nor a database.
#include <bisector/recognizer/database.h>

#include <sqlite3.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "cli_run.h"
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::recognizer;
namespace fs = std::filesystem;

using test::Run;
using test::run;
using test::slurp;

namespace {

std::string tmp(const std::string& name) { return test::tmp_path("cli_info_", name); }

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << bytes;
}

// A small database made the way users make one: 5 synthetic clips (the table's first five:
// different classes and objects), indexed with one IBS and one baseline method at 5 Hz.
// (ctest runs each test case in its own process, in parallel: one test case owns these files.)
std::string indexed_db() {
  const std::string dir = tmp("clips");
  const std::string path = tmp("index.db");
  fs::remove_all(dir);
  for (const char* ext : {"", "-wal", "-shm"}) fs::remove(path + ext);
  Run r = run("synth --out " + dir + " --clips 5 --rate 30 --seed 3");
  INFO(r.out);
  REQUIRE(r.code == 0);
  r = run("index " + dir + " -o " + path + " --methods multi_pfh,pos --rate 5 --threads 1");
  INFO(r.out);
  REQUIRE(r.code == 0);
  return path;
}

// What the manifest says the clips are: label -> object -> count.
std::map<std::string, std::map<std::string, int>> manifest_counts() {
  std::istringstream in(slurp(tmp("clips") + "/manifest.tsv"));
  std::string line;
  std::getline(in, line);  // header
  std::vector<std::string> cols;
  {
    std::istringstream h(line);
    std::string c;
    while (std::getline(h, c, '\t')) cols.push_back(c);
  }
  const auto col = [&](const std::string& name) {
    const auto it = std::find(cols.begin(), cols.end(), name);
    REQUIRE(it != cols.end());
    return size_t(it - cols.begin());
  };
  const size_t ci = col("class"), oi = col("object");
  std::map<std::string, std::map<std::string, int>> out;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::istringstream l(line);
    std::string c;
    while (std::getline(l, c, '\t')) f.push_back(c);
    out[f.at(ci)][f.at(oi)]++;
  }
  return out;
}

}  // namespace

TEST_CASE("bisector info describes an interaction database") {
  const std::string path = indexed_db();
  // Thresholds as the live recognizer stores them: for all clips and for one object's.
  {
    auto db = Database::open(path);
    REQUIRE(db.ok());
    REQUIRE(db->set_class_threshold("pick_up", 0.0125).ok());
    REQUIRE(db->set_class_threshold("hold", 0.5, "large_bin").ok());
  }
  const auto truth = manifest_counts();
  int clips = 0;
  for (const auto& [l, m] : truth)
    for (const auto& [o, n] : m) clips += n;
  REQUIRE(clips == 5);

  const std::string before = slurp(path);
  const auto mtime = fs::last_write_time(path);
  const Run r = run("info " + path);
  INFO(r.out);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("(SQLite, schema " + std::to_string(recognizer::kSchemaVersion) + ")"));
  CHECK_THAT(r.out, Catch::Contains("sessions   5 indexed, 0 failed"));
  CHECK_THAT(r.out, Catch::Contains("clips      5\n"));
  // One row per object with the manifest's count under its class.
  for (const auto& [label, by_obj] : truth) {
    CHECK_THAT(r.out, Catch::Contains(label));
    for (const auto& [obj, n] : by_obj) CHECK_THAT(r.out, Catch::Contains("  " + obj));
  }
  CHECK_THAT(r.out, Catch::Contains("multi_pfh") && Catch::Contains("pos"));
  CHECK_THAT(r.out, Catch::Contains("feature rate 5 Hz (stored)"));
  CHECK_THAT(r.out, Catch::Contains("all clips      pick_up 0.0125"));
  CHECK_THAT(r.out, Catch::Contains("large_bin      hold 0.5"));

  // The JSON carries the same numbers, checked against the database itself.
  const Run j = run("info --json " + path);
  INFO(j.out);
  REQUIRE(j.code == 0);
  CHECK(j.out.front() == '{');
  const nlohmann::json js = nlohmann::json::parse(j.out);
  CHECK(js["type"] == "interaction database");
  CHECK(js["clip_count"] == 5);
  auto db = Database::open_read_only(path);
  REQUIRE(db.ok());
  auto info = db->info();
  REQUIRE(info.ok());
  CHECK(info->clip_count == 5);
  CHECK(info->clips_by_object == truth);
  REQUIRE(info->methods.count("multi_pfh"));
  REQUIRE(info->methods.count("pos"));
  for (const char* m : {"multi_pfh", "pos"}) {
    INFO(m);
    const MethodSummary& s = info->methods.at(m);
    CHECK(s.clips == 5);
    REQUIRE(s.feature_rate);
    CHECK(*s.feature_rate == 5.0);
    // Key-frame counts agree with the stored clips, decoded the ordinary way.
    auto recs = db->clip_records(m);
    REQUIRE(recs.ok());
    int64_t total = 0, frames = 0;
    int lo = 1 << 30, hi = 0;
    for (const auto& c : *recs) {
      const int n = static_cast<int>(c.keyframes.at(0).indices.size());
      total += n, frames += c.keyframes.at(0).frames;
      lo = std::min(lo, n), hi = std::max(hi, n);
    }
    CHECK(s.keyframes == total);
    CHECK(s.min_keyframes == lo);
    CHECK(s.max_keyframes == hi);
    CHECK(s.frames == frames);
    CHECK(total > 5);
    // Frames were selected at 5 per second of clip.
    CHECK(double(s.frames) / s.seconds == Approx(5.0).margin(0.6));
    CHECK_THAT(j.out, Catch::Contains("\"keyframes\" : " + std::to_string(total)) ||
                          Catch::Contains("\"keyframes\": " + std::to_string(total)));
    REQUIRE(s.versions.size() == 1);
    CHECK(js["methods"][m]["keyframes"] == total);
    CHECK(js["methods"][m]["feature_rate"] == 5.0);
  }
  CHECK(info->thresholds == std::map<std::string, double>{{"pick_up", 0.0125}});
  CHECK(info->object_thresholds.at("large_bin").at("hold") == 0.5);
  // Describing is read-only: the file is as it was (no migration, no journal-mode change).
  CHECK(slurp(path) == before);
  CHECK(fs::last_write_time(path) == mtime);
}

TEST_CASE("bisector info refuses files that are neither sessions nor databases") {
  const std::string text = tmp("notes.txt");
  write_file(text, "hello, world\n");
  Run r = run("info " + text);
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains(text + ": byte 0: neither a session") &&
                        Catch::Contains("starts with 68 65 6c 6c 6f 2c 20 77"));

  const std::string empty = tmp("empty.bin");
  write_file(empty, "");
  r = run("info " + empty);
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains(empty + ": byte 0: empty file"));

  const std::string cut = tmp("cut.db");
  write_file(cut, std::string("SQLite form"));
  r = run("info " + cut);
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains(cut + ": byte 11: truncated SQLite header"));

  // An SQLite header followed by garbage: SQLite's own verdict, with the file named.
  const std::string junk = tmp("junk.db");
  write_file(junk, std::string("SQLite format 3\0", 16) + std::string(5000, '\x5a'));
  r = run("info " + junk);
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains(junk + ": not a usable SQLite database"));

  // A real SQLite database of something else.
  const std::string other = tmp("other.db");
  fs::remove(other);
  {
    sqlite3* h = nullptr;
    REQUIRE(sqlite3_open(other.c_str(), &h) == SQLITE_OK);
    REQUIRE(sqlite3_exec(h, "CREATE TABLE recipes (name TEXT)", nullptr, nullptr, nullptr) ==
            SQLITE_OK);
    sqlite3_close(h);
  }
  r = run("info " + other);
  CHECK(r.code == 1);
  CHECK_THAT(r.out,
             Catch::Contains(other + ": an SQLite database, but not an interaction database"));

  // A session file still goes to the session reader, whose errors explain a damaged magic.
  const std::string crlf = tmp("crlf.bsn");
  write_file(crlf, std::string("\x89"
                               "BSN\r\r\n\x1a\n",
                               9) +
                       std::string(40, '\0'));
  r = run("info " + crlf);
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains("text-mode transfer"));

  r = run("info " + std::string(BISECTOR_TEST_TMP));
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains("a directory"));
}
