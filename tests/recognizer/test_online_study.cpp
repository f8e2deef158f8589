// The studies of the online recognizer over kept features (eval-online's --sweep,
// --calibrate-by-subject, --explain), against a real SQLite database of templates.
#include <bisector/recognizer/database.h>
#include <bisector/recognizer/methods.h>
#include <bisector/recognizer/online_study.h>

#include <catch2/catch.hpp>

#include "db_test_support.h"
#include "online_test_support.h"

#include <cmath>

using namespace bisector;
using namespace bisector::recognizer;
using test::feat;

namespace {

/// Two pick-ups (x rising 0.1 -> 0.7) and two put-downs (falling), key-frames 0.2 s apart.
std::string template_db(const std::string& name) {
  const std::string path = test::fresh_sqlite(name);
  auto db = Database::open(path);
  REQUIRE(db.ok());
  const std::vector<std::pair<std::string, std::vector<double>>> clips = {
      {"pick_up", {0.1, 0.3, 0.5, 0.7}},
      {"pick_up", {0.102, 0.302, 0.502, 0.702}},
      {"put_down", {0.7, 0.5, 0.3, 0.1}},
      {"put_down", {0.702, 0.502, 0.302, 0.102}},
  };
  std::vector<ClipRecord> recs;
  for (size_t i = 0; i < clips.size(); ++i) {
    ClipRecord c;
    c.label = clips[i].first, c.object = "box", c.session_path = "/data/study", c.session_hash = "study";
    c.segment = int(i), c.frame_begin = 100 * int64_t(i), c.frame_end = 100 * int64_t(i) + 9;
    c.start = -0.2, c.end = 0.9;
    ClipKeyframes k;
    k.method = "multi_pfh", k.method_version = 1, k.method_params = "test";
    k.indices = {0, 2, 4, 6}, k.times = {0.0, 0.2, 0.4, 0.6}, k.frames = 10;
    for (double x : clips[i].second) k.blobs.push_back(encode_frame_feature(feat(x)));
    c.keyframes.push_back(k);
    recs.push_back(c);
  }
  REQUIRE(db->add_session({"study", "/data/study", "indexed", "", 0}, recs).ok());
  return path;
}

/// A session of `subject`: idle, a pick-up from 2 s, idle, a put-down from 6 s, idle; feature
/// frames every 0.05 s, the truth segments around each. The interactions lie between the two
/// templates of their class (0.001 from each; the feature's bins
/// are narrow, so distances grow with the offset only for offsets this small), near but never exactly on one.
ReplayedSession session(const std::string& file, const std::string& subject) {
  ReplayedSession s{file, subject, "box", {}, {}};
  double t = 0;
  auto feed = [&](double x, double dur) {
    for (double e = t + dur; t < e - 1e-9; t += 0.05) s.features.push_back(feat(x, t));
  };
  feed(0.95, 2.0);
  for (double x : {0.101, 0.301, 0.501, 0.701}) feed(x, 0.2);
  feed(0.95, 3.2);
  for (double x : {0.701, 0.501, 0.301, 0.101}) feed(x, 0.2);
  feed(0.95, 2.0);
  s.truth = {{"pick_up", 1.8, 3.1}, {"put_down", 5.8, 7.1}};
  return s;
}

PipelineConfig study_config() {
  PipelineConfig cfg;
  cfg.keyframes.threshold = 0.01;
  cfg.recognizer.min_duration = 0.2;
  cfg.recognizer.stretch_penalty = 0.002;
  return cfg;
}

}  // namespace

TEST_CASE("rerun recognises each true segment of kept features with the database's templates") {
  const std::string db = template_db("study_rerun.db");
  SetupCache setups(db, study_config());
  const auto events = rerun(session("a.bsn", "s1"), setups);
  const auto score = score_events(events, session("a.bsn", "s1").truth);
  CHECK(score.tp == 2);
  CHECK(score.fp == 0);
  CHECK(score.fn == 0);
  // Loaded once per object: the same setup again, its thresholds at scale 1, scaled on demand.
  CHECK(&setups.base("box") == &setups.base("box"));
  const auto& base = setups.base("box").thresholds;
  REQUIRE(!base.empty());
  for (const auto& [label, v] : setups.thresholds("box", 0.5)) CHECK(v == Approx(0.5 * base.at(label)));
  for (const auto& [label, v] : setups.thresholds("box"))
    CHECK(v == Approx(study_config().recognizer.threshold_scale * base.at(label)));
  // Settings in place of the configuration's: a scale near zero finds nothing.
  CHECK(rerun(session("a.bsn", "s1"), setups, RerunSettings{1e-6, study_config().recognizer.max_wait}).empty());
  SetupCache none(test::fresh_sqlite("study_empty.db"), study_config());
  CHECK_THROWS_WITH(none.base("box"), Catch::Contains("no clips"));
}

TEST_CASE("a sweep scores every penalty, wait and scale, nested in that order") {
  const std::string db = template_db("study_sweep.db");
  const std::vector<ReplayedSession> sessions = {session("a.bsn", "s1"), session("b.bsn", "s2")};
  const auto rows = sweep(sessions, db, study_config(), {1e-6, 1.0}, {0.002, 0.004}, {});
  REQUIRE(rows.size() == 4);
  CHECK(rows[0].stretch_penalty == 0.002);
  CHECK(rows[1].stretch_penalty == 0.002);
  CHECK(rows[2].stretch_penalty == 0.004);
  for (const auto& r : rows) CHECK(r.max_wait == study_config().recognizer.max_wait);
  // A threshold scaled to nothing recognises nothing; the calibrated one all four segments.
  CHECK(rows[0].threshold_scale == 1e-6);
  CHECK(rows[0].score.tp == 0);
  CHECK(rows[0].score.fn == 4);
  CHECK(rows[1].score.tp == 4);
  CHECK(rows[1].score.f1 == Approx(1.0));
}

TEST_CASE("per-subject calibration picks each subject's scale on the others, scores it held out") {
  const std::string db = template_db("study_calibrate.db");
  // Subject s3's sessions have no interactions but the truth says two: a scale cannot help it.
  ReplayedSession idle = session("c.bsn", "s3");
  idle.features.clear();
  for (double t = 0; t < 9.0; t += 0.05) idle.features.push_back(feat(0.95, t));
  const std::vector<ReplayedSession> sessions = {session("a.bsn", "s1"), session("b.bsn", "s2"), idle};
  const auto c = calibrate_by_subject(sessions, db, study_config(), {1e-6, 1.0});
  REQUIRE(c.subjects.size() == 3);
  for (const auto& s : c.subjects) {
    INFO(s.subject);
    CHECK(s.scale == 1.0);  // on the other subjects 1.0 finds their interactions, 1e-6 none
    CHECK(s.f1_others > 0.0);
  }
  CHECK(c.subjects[0].held_out.tp == 2);
  CHECK(c.subjects[2].held_out.tp == 0);
  CHECK(c.subjects[2].held_out.fn == 2);
  CHECK(c.pooled.tp == 4);
  CHECK(c.pooled.fn == 2);
  CHECK(c.pooled.recall == Approx(4.0 / 6.0));
  CHECK_THROWS_WITH(calibrate_by_subject({sessions[0]}, db, study_config(), {1.0}),
                    Catch::Contains("at least two subjects"));
  CHECK_THROWS_WITH(calibrate_by_subject(sessions, db, study_config(), {}), Catch::Contains("--sweep"));
}

TEST_CASE("explain: each true segment's own class aligns nearest, within its threshold") {
  const std::string db = template_db("study_explain.db");
  SetupCache setups(db, study_config());
  const auto ex = explain({session("a.bsn", "s1")}, setups);
  REQUIRE(ex.size() == 2);
  for (const auto& e : ex) {
    INFO(e.segment.label);
    CHECK(e.file == "a.bsn");
    // Frames every 0.05 s over the segment and 0.5 s either side.
    CHECK(double(e.frames) == Approx((e.segment.end - e.segment.start + 1.0) / 0.05).margin(1.5));
    REQUIRE(e.classes.size() == 2);
    const ClassDistance& own = e.classes[0].label == e.segment.label ? e.classes[0] : e.classes[1];
    const ClassDistance& other = e.classes[0].label == e.segment.label ? e.classes[1] : e.classes[0];
    REQUIRE(own.threshold);
    CHECK(own.distance < *own.threshold);
    CHECK(own.distance < other.distance);
    CHECK(own.clip > 0);
  }
}
