// End to end on a continuous session: the box's clips of the synthetic dataset indexed into a
// database, a continuous session with the box replayed at factor 0 through the whole live
// pipeline, the events scored against its annotated segments.
#include <bisector/pipeline/feature.h>
#include <bisector/pipeline/frame_assembly.h>
#include <bisector/recognizer/database.h>
#include <bisector/recognizer/indexer.h>
#include <bisector/recognizer/methods.h>
#include <bisector/recognizer/online_eval.h>
#include <bisector/live/pipeline.h>
#include <bisector/recognizer/online_setup.h>
#include <bisector/live/sinks.h>
#include <bisector/replay/replay_source.h>
#include <bisector/synth/generator.h>

#include <catch2/catch.hpp>

#include <filesystem>
#include <sstream>
#include "test_tmp.h"

using namespace bisector;

TEST_CASE("a continuous session replayed through the live pipeline: its interactions are recognised", "[slow]") {
  PipelineConfig cfg = default_pipeline_config();
  cfg.live.feature_rate = 10.0;
  cfg.live.feature_threads = 2;

  // The box's clips of the dataset table (25 of 185) at 30 Hz, written and indexed as
  // `bisector synth` and `bisector index` do, the recognizer loaded as `bisector live` does.
  const std::string dir = std::string(BISECTOR_TEST_TMP) + "/continuous_replay";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::vector<std::string> files;
  for (const auto& spec : synth::default_dataset_specs(1, 185, 30.0))
    if (spec.object == "box") {
      files.push_back(dir + "/" + spec.id + ".bsn");
      synth::write_session(files.back(), synth::generate_clip(spec));
    }
  REQUIRE(files.size() >= 20);
  {
    auto db = recognizer::Database::open(dir + "/interactions.db");
    REQUIRE(db.ok());
    recognizer::IndexOptions io;
    io.methods = {"multi_pfh"};
    io.config = cfg;
    const auto rep = recognizer::index_sessions(*db, files, io);
    REQUIRE(rep.problems.empty());
  }
  auto setup = recognizer::load_recognizer(dir + "/interactions.db", cfg, "box");
  REQUIRE(setup.ok());
  const auto& thresholds = setup->thresholds;
  for (const char* c : {"pick_up", "put_down", "hold", "step_over"}) CHECK(thresholds.count(c));
  {
    // Stored thresholds belong to the frame distance they were made with: loaded again they are
    // the database's; with the extended feature's position term (w3) they are computed anew, and
    // larger (the term only adds); back under the default, recomputed again.
    auto again = recognizer::load_recognizer(dir + "/interactions.db", cfg, "box");
    REQUIRE(again.ok());
    CHECK(again->threshold_origin == "database");
    CHECK(again->thresholds == thresholds);
    PipelineConfig extended = cfg;
    extended.feature.w3 = recognizer::kPositionWeight;
    auto ext = recognizer::load_recognizer(dir + "/interactions.db", extended, "box");
    REQUIRE(ext.ok());
    CHECK(ext->threshold_origin == "computed and stored");
    int larger = 0;
    for (const auto& [label, v] : ext->thresholds) {
      CHECK(v >= thresholds.at(label));
      larger += v > thresholds.at(label);
    }
    CHECK(larger > 0);
    auto back = recognizer::load_recognizer(dir + "/interactions.db", cfg, "box");
    REQUIRE(back.ok());
    CHECK(back->threshold_origin == "computed and stored");
    for (const auto& [label, v] : back->thresholds) CHECK(v == Approx(thresholds.at(label)));
  }

  synth::ContinuousOptions co;
  co.seed = 11;
  co.interactions = 6;
  co.rate = 120.0;
  co.object = "box";
  auto session = std::make_shared<const replay::Session>(synth::simulate_continuous(co, 1).session);
  replay::ReplayOptions rep;
  rep.factor = 0.0;
  replay::ReplaySource source(session, rep, "continuous");
  recognizer::OnlineRecognizer rec(setup->templates, thresholds, cfg, recognizer::recognizer_options(cfg));
  live::LiveOptions lo;
  lo.cfg = cfg;
  live::OnlinePipeline pipeline(source, session->rig, std::move(rec), lo);
  live::CollectSink sink;
  pipeline.add_sink(&sink);
  const auto c = pipeline.run();
  CHECK(c.dropped == 0);
  CHECK(c.samples == session->samples.size());

  std::vector<recognizer::TruthSegment> truth;
  for (const auto& a : session->annotations) truth.push_back({a.label, a.start, a.end});
  const auto s = recognizer::score_events(sink.events, truth);
  std::ostringstream what;
  for (const auto& t : truth) what << "true " << t.label << " " << t.start << " - " << t.end << "\n";
  for (const auto& e : sink.events)
    what << "event " << e.label << " " << e.start_time << " - " << e.end_time << " at " << e.emitted_at << " score "
         << e.score << "\n";
  for (const auto& [label, v] : thresholds) what << "threshold " << label << " " << v << "\n";
  INFO(what.str() << "TP " << s.tp << " FP " << s.fp << " FN " << s.fn);
  REQUIRE(s.tp + s.fn >= 3);  // the session holds at least three scored interactions
  // Tolerant but real: on the 7-session evaluation (docs/online.md) F1 is 0.83.
  CHECK(s.f1 >= 0.6);
  CHECK(s.precision >= 0.6);
  CHECK(s.median_latency < 1.5);
}
