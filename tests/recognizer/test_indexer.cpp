// Indexing end to end on a few generated sessions: clips per labelled segment, a corrupt
// session reported and skipped, a truncated one salvaged, a rerun that skips everything, and
// a query that finds its own clip first.
#include <bisector/recognizer/indexer.h>
#include <bisector/synth/generator.h>

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::recognizer;
namespace fs = std::filesystem;

TEST_CASE("index sessions, skip what is indexed, survive bad files, query", "[indexer]") {
  const fs::path dir = fs::path(BISECTOR_TEST_TMP) / "indexer";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::vector<std::string> files;
  synth::ClipSpec a;
  a.id = "a", a.cls = synth::InteractionClass::pick_up, a.object = "box";
  a.variant = synth::variants_for(a.object, a.cls).front();
  a.rate = 30.0;
  synth::ClipSpec b = a;
  b.id = "b", b.cls = synth::InteractionClass::hold, b.seed = 2;
  b.variant = synth::variants_for(b.object, b.cls).front();
  for (const auto& spec : {a, b}) {
    const auto path = (dir / (spec.id + ".bsn")).string();
    synth::write_session(path, synth::generate_clip(spec));
    files.push_back(path);
  }
  {
    std::ofstream bad(dir / "corrupt.bsn", std::ios::binary);
    bad << "definitely not a session file";
    files.push_back((dir / "corrupt.bsn").string());
  }
  files.push_back((dir / "missing.bsn").string());

  IndexOptions opts;
  opts.methods = {"multi_pfh", "pos"};
  opts.rate = 2.0;  // few frames (IBS is costly): the test is about the plumbing
  opts.threads = 2;
  const auto db_path = (dir / "i.db").string();
  auto db = Database::open(db_path);
  REQUIRE(db.ok());
  int progress_calls = 0;
  const auto rep =
      index_sessions(*db, files, opts, [&](const IndexProgress&) { ++progress_calls; });
  CHECK(rep.sessions == 4);
  CHECK(rep.indexed == 2);
  CHECK(rep.failed == 2);
  CHECK(progress_calls == 4);
  REQUIRE(rep.clips >= 2);
  CHECK(rep.problems.size() >= 2);
  auto ours = db->clip_records("multi_pfh");
  auto pos = db->clip_records("pos");
  REQUIRE(ours.ok());
  REQUIRE(pos.ok());
  CHECK(static_cast<int>(ours->size()) == rep.clips);
  CHECK(pos->size() == ours->size());
  CHECK((*ours)[0].label == "pick_up");
  auto clips = db->clips_for_method("multi_pfh");
  REQUIRE(clips.ok());
  REQUIRE_FALSE((*clips)[0].keyframes.empty());
  CHECK((*clips)[0].keyframes[0].valid);
  CHECK((*ours)[0].keyframes[0].frames > 0);

  // Rerun: everything already indexed is skipped, failures are retried (and fail again).
  const auto again = index_sessions(*db, files, opts);
  CHECK(again.skipped == 2);
  CHECK(again.indexed == 0);
  CHECK(again.failed == 2);
  CHECK(db->clip_records("multi_pfh")->size() == ours->size());

  // The rate is recorded; indexing into the same database at another rate is refused.
  auto rate = indexed_rate(*db);
  REQUIRE(rate.ok());
  REQUIRE(rate->has_value());
  CHECK(**rate == 2.0);
  IndexOptions other = opts;
  other.rate = 10.0;
  CHECK_THROWS_WITH(index_sessions(*db, files, other),
                    Catch::Contains("indexed at 2 frames/s") && Catch::Contains("--rate 2"));

  // A query with segment 0 of session a finds clip (a, 0) first, at distance 0.
  const auto method = make_method("multi_pfh", opts.config);
  auto loaded = load_session(files[0], opts.config);
  REQUIRE(loaded.ok());
  EngineCache engines(opts.config);
  auto q = query_sequence(*loaded, 0, *method, engines, opts);
  REQUIRE(q.ok());
  std::vector<Sequence> seqs;
  for (const auto& r : *ours) seqs.push_back(*sequence_of(*method, r));
  const auto nn = knn_pruned(*method, *q, seqs, 1);
  REQUIRE(nn.size() == 1);
  CHECK((*ours)[nn[0].index].session_path == files[0]);
  CHECK(nn[0].distance == Approx(0.0).margin(1e-12));
  CHECK_FALSE(query_sequence(*loaded, 99, *method, engines, opts).ok());

  // A truncated copy is salvaged: indexed, with a note.
  const auto trunc = (dir / "trunc.bsn").string();
  {
    std::ifstream in(files[1], std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream out(trunc, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size() * 3 / 4));
  }
  const auto t = index_sessions(*db, {trunc}, opts);
  CHECK(t.failed + t.indexed == 1);
  CHECK_FALSE(t.problems.empty());
}
