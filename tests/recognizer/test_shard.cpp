// Sharded indexing: parts by content hash (deterministic, a partition, stable when sessions are
// added); merging the parts gives the single-machine database; mismatching parts are refused.
#include <bisector/recognizer/indexer.h>
#include <bisector/recognizer/merge.h>
#include <bisector/recognizer/shard.h>
#include <bisector/synth/generator.h>

#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::recognizer;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(BISECTOR_TEST_TMP) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<std::string> text_files(const fs::path& dir, int from, int to) {
  std::vector<std::string> out;
  for (int i = from; i < to; ++i) {
    const auto p = (dir / ("s" + std::to_string(i) + ".bsn")).string();
    std::ofstream(p) << "session " << i;
    out.push_back(p);
  }
  return out;
}

// A database made through the API: `sessions` of one clip each ("pos" key-frames).
void make_db(const std::string& path, const std::vector<std::string>& hashes,
             const std::string& rate = "2", int version = 1) {
  fs::remove(path);
  auto db = Database::open(path);
  REQUIRE(db.ok());
  REQUIRE(db->set_meta("index.feature_rate", rate).ok());
  for (const auto& h : hashes) {
    ClipRecord c;
    c.label = "pick_up", c.object = "box", c.session_path = "/s/" + h + ".bsn", c.session_hash = h;
    c.segment = 0, c.frame_begin = 0, c.frame_end = 10, c.start = 0, c.end = 1;
    c.keyframes.push_back(
        ClipKeyframes{"pos", version, "p", {0, 5}, {0.0, 0.5}, {{1, 2}, {3, 4}}, 10, 0});
    REQUIRE(db->add_session(SessionRecord{h, c.session_path, "indexed", "", 0}, {c}).ok());
  }
}

std::string merge_error(const std::vector<std::string>& parts, const std::string& out) {
  fs::remove(out);
  auto r = merge_databases(parts, out);
  REQUIRE_FALSE(r.ok());
  return r.error().to_string();
}

}  // namespace

TEST_CASE("a part I/N is parsed and checked", "[shard]") {
  auto s = parse_shard("2/3");
  REQUIRE(s.ok());
  CHECK(s->index == 2);
  CHECK(s->count == 3);
  CHECK(to_string(*s) == "2/3");
  CHECK_THAT(parse_shard("3/3").error().message, Catch::Contains("0 to 2"));
  for (const char* bad : {"-1/3", "1/0", "2", "a/b", "1/3x", "", "1/"})
    CHECK_FALSE(parse_shard(bad).ok());
}

TEST_CASE("shards are deterministic, partition the sessions and are stable when sessions are added",
          "[shard]") {
  CHECK(shard_of_hash("0123456789abcdef", 7) == shard_of_hash("0123456789abcdef", 7));
  CHECK(shard_of_hash("0123456789abcdef", 1) == 0);
  std::map<int, int> counts;
  for (int i = 0; i < 2000; ++i) {
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016x", 0x1000u + static_cast<unsigned>(i));
    const int s = shard_of_hash(hex, 4);
    REQUIRE(s >= 0);
    REQUIRE(s < 4);
    ++counts[s];
  }
  for (const auto& [s, n] : counts) CHECK(n > 400);  // about 500 each, even for sequential hashes
  CHECK(counts.size() == 4);

  const auto dir = fresh_dir("shard_files");
  const auto first = text_files(dir, 0, 30);
  const int n = 3;
  std::map<std::string, int> part_of;
  for (int i = 0; i < n; ++i)
    for (const auto& f : select_shard(first, {i, n})) {
      CHECK(part_of.emplace(f, i).second);  // in one part only
    }
  CHECK(part_of.size() == first.size());  // and in one at least
  CHECK(select_shard(first, {0, 1}) == first);
  CHECK(select_shard(first, {1, n}) == select_shard(first, {1, n}));

  auto more = first;
  for (const auto& f : text_files(dir, 30, 60)) more.push_back(f);
  for (int i = 0; i < n; ++i)
    for (const auto& f : select_shard(more, {i, n}))
      if (part_of.count(f)) CHECK(part_of[f] == i);
  // The part follows the content, not the name.
  fs::rename(first[0], dir / "renamed.bsn");
  CHECK(select_shard({(dir / "renamed.bsn").string()}, {part_of[first[0]], n}).size() == 1);
}

TEST_CASE("the merge of the parts is the single-machine database", "[shard][merge]") {
  const auto dir = fresh_dir("shard_merge");
  std::vector<std::string> files;
  synth::ClipSpec spec;
  spec.object = "box", spec.rate = 30.0;
  const synth::InteractionClass classes[] = {synth::InteractionClass::pick_up,
                                             synth::InteractionClass::hold,
                                             synth::InteractionClass::put_down};
  for (int i = 0; i < 6; ++i) {
    spec.id = "c" + std::to_string(i), spec.cls = classes[i % 3], spec.seed = 10 + i;
    spec.variant = synth::variants_for(spec.object, spec.cls).front();
    const auto path = (dir / (spec.id + ".bsn")).string();
    synth::write_session(path, synth::generate_clip(spec));
    files.push_back(path);
  }
  std::ofstream(dir / "corrupt.bsn") << "not a session";
  files.push_back((dir / "corrupt.bsn").string());
  std::sort(files.begin(), files.end());

  IndexOptions opts;
  opts.methods = {"pos", "rela_dis"};  // no IBS: the test is about the bookkeeping
  opts.rate = 5.0;
  opts.threads = 1;
  auto single = Database::open((dir / "single.db").string());
  REQUIRE(single.ok());
  const auto all = index_sessions(*single, files, opts);
  REQUIRE(all.indexed == 6);
  REQUIRE(all.failed == 1);

  const int n = 3;
  std::vector<std::string> parts;
  int nonempty = 0;
  for (int i = 0; i < n; ++i) {
    parts.push_back((dir / ("part-" + std::to_string(i) + ".db")).string());
    auto db = Database::open(parts.back());
    REQUIRE(db.ok());
    REQUIRE(record_shard(*db, {i, n}).ok());
    const auto mine = select_shard(files, {i, n});
    nonempty += !mine.empty();
    index_sessions(*db, mine, opts);
    if (i == 0) REQUIRE(db->set_class_threshold("pick_up", 0.5).ok());  // stale in the merge
  }
  CHECK(nonempty >= 2);  // else the test would not test the ordering of ids across parts
  const auto merged_path = (dir / "merged.db").string();
  auto rep = merge_databases(parts, merged_path);
  REQUIRE(rep.ok());
  CHECK(rep->sessions == 7);
  CHECK(rep->failed == 1);
  CHECK(rep->clips == all.clips);
  CHECK(rep->notes.size() == 1);
  auto merged = Database::open(merged_path);
  REQUIRE(merged.ok());
  auto diff = database_differences(*single, *merged, 0);
  REQUIRE(diff.ok());
  CHECK(diff->empty());
  for (const auto& d : *diff) UNSCOPED_INFO(d);
  CHECK(merged->class_thresholds()->empty());

  // The comparison sees a difference: here one meta entry.
  REQUIRE(merged->set_meta("index.extra", "1").ok());
  diff = database_differences(*single, *merged, 0);
  REQUIRE(diff.ok());
  REQUIRE(diff->size() == 1);
  CHECK_THAT(diff->front(), Catch::Contains("index.extra"));

  // Merging again into the now full output is refused; so are parts of which one is missing.
  auto again = merge_databases(parts, merged_path);
  REQUIRE_FALSE(again.ok());
  CHECK_THAT(again.error().to_string(), Catch::Contains("merged.db") && Catch::Contains("already"));
  CHECK_THAT(merge_error({parts[0], parts[2]}, (dir / "m2.db").string()), Catch::Contains("1/3"));
  CHECK_THAT(merge_error({parts[0], parts[1], parts[2], parts[1]}, (dir / "m3.db").string()),
             Catch::Contains("again"));
}

TEST_CASE("merge refuses parts that do not fit together, naming the file", "[merge]") {
  const auto dir = fresh_dir("merge_refuse");
  const auto p = [&](const char* name) { return (dir / name).string(); };
  make_db(p("a.db"), {"00000000000000a1", "00000000000000a2"});
  make_db(p("b.db"), {"00000000000000b1"});
  make_db(p("rate.db"), {"00000000000000c1"}, "10");
  make_db(p("version.db"), {"00000000000000d1"}, "2", 2);
  make_db(p("overlap.db"), {"00000000000000a2"});
  std::ofstream(p("text.db")) << "not a database";

  // Two parts that fit: sessions in path order, so clip ids follow it.
  {
    auto r = merge_databases({p("b.db"), p("a.db")}, p("ok.db"));
    REQUIRE(r.ok());
    auto out = Database::open(p("ok.db"));
    CHECK(r->clips == 3);
    auto clips = out->all_clip_records();
    REQUIRE(clips->size() == 3);
    CHECK((*clips)[0].session_hash == "00000000000000a1");
    CHECK((*clips)[2].session_hash == "00000000000000b1");
    CHECK((*clips)[2].id == 3);
  }
  const auto out = p("out.db");
  CHECK_THAT(merge_error({p("a.db"), p("rate.db")}, out),
             Catch::Contains("rate.db") && Catch::Contains("index.feature_rate"));
  CHECK_THAT(merge_error({p("a.db"), p("version.db")}, out),
             Catch::Contains("version.db") && Catch::Contains("methods pos v2"));
  CHECK_THAT(merge_error({p("a.db"), p("overlap.db")}, out),
             Catch::Contains("overlap.db") && Catch::Contains("00000000000000a2") &&
                 Catch::Contains("overlap"));
  CHECK_THAT(merge_error({p("a.db"), p("missing.db")}, out),
             Catch::Contains("missing.db: no such database"));
  CHECK_THAT(merge_error({p("a.db"), p("text.db")}, out), Catch::Contains("text.db"));
  CHECK_FALSE(fs::exists(out));  // refused parts leave no output behind
  CHECK_THAT(merge_error({}, out), Catch::Contains("no parts"));
  // An output whose meta disagrees with the parts.
  fs::remove(out);
  {
    REQUIRE(Database::open(out)->set_meta("index.feature_rate", "30").ok());
    auto r = merge_databases({p("a.db")}, out);
    REQUIRE_FALSE(r.ok());
    CHECK_THAT(r.error().to_string(), Catch::Contains("out.db") && Catch::Contains("'30'"));
  }
}
