// The evaluation on tiny datasets whose average precision is worked out by hand.
#include <bisector/recognizer/eval.h>

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::recognizer;

TEST_CASE("average precision and interpolated precision of one ranking", "[eval]") {
  // Relevant at ranks 1 and 3 of 2: AP = (1/1 + 2/3) / 2.
  auto s = score_ranking({true, false, true, false}, 2);
  CHECK(s.ap == Approx((1.0 + 2.0 / 3.0) / 2.0));
  REQUIRE(s.precision.size() == kRecallLevels);
  CHECK(s.precision[0] == Approx(1.0));   // recall 0
  CHECK(s.precision[10] == Approx(1.0));  // recall 0.5: reached at rank 1
  CHECK(s.precision[11] == Approx(2.0 / 3.0));
  CHECK(s.precision[20] == Approx(2.0 / 3.0));
  // A relevant item never retrieved counts as precision 0 in the mean.
  s = score_ranking({true, false, true}, 3);
  CHECK(s.ap == Approx((1.0 + 2.0 / 3.0) / 3.0));
  CHECK(s.precision[20] == 0.0);
  CHECK(score_ranking({false, false}, 0).ap == 0.0);
}

TEST_CASE("leave-one-out over a hand-made distance matrix", "[eval]") {
  // Clips: 0, 1 pick_up; 2, 3 hold; 4 a distractor.
  const std::vector<std::string> labels = {"pick_up", "pick_up", "hold", "hold", "other:wave"};
  DistanceMatrix d(5, std::vector<double>(5, 0.0));
  auto set = [&](int i, int j, double v) { d[i][j] = d[j][i] = v; };
  set(0, 1, 0.1), set(0, 2, 0.5), set(0, 3, 0.6), set(0, 4, 0.05);
  set(1, 2, 0.2), set(1, 3, 0.7), set(1, 4, 0.9);
  set(2, 3, 0.3), set(2, 4, 0.8), set(3, 4, 0.4);
  const auto r = evaluate_distances("test", d, labels);
  // Query 0 ranks 4, 1, 2, 3: its one relevant clip at rank 2, AP 1/2. Query 1 ranks 0 first:
  // AP 1. Query 2 ranks 1, 3, ...: AP 1/2. Query 3 ranks 2 first: AP 1.
  REQUIRE(r.classes.size() == 4);
  CHECK(r.classes[0].label == "pick_up");
  CHECK(r.classes[0].queries == 2);
  CHECK(r.classes[0].ap == Approx(0.75));
  CHECK(r.classes[2].label == "hold");
  CHECK(r.classes[2].queries == 2);
  CHECK(r.classes[2].ap == Approx(0.75));
  CHECK(r.classes[1].queries == 0);  // no put_down clips: left out of the mean
  CHECK(r.classes[3].queries == 0);
  CHECK(r.map == Approx(0.75));
  CHECK(r.classes[0].precision[0] == Approx(0.75));
  CHECK(r.classes[0].precision[20] == Approx(0.75));
  CHECK(r.clips == 5);
}

TEST_CASE("equal distances rank by clip order", "[eval]") {
  const std::vector<std::string> labels = {"step_over", "other", "step_over"};
  DistanceMatrix d(3, std::vector<double>(3, 1.0));
  // Query 0: clips 1 and 2 tie; 1 (a distractor) comes first: AP 1/2. Query 2: 0 first: AP 1.
  const auto r = evaluate_distances("ties", d, labels);
  CHECK(r.classes[3].ap == Approx(0.75));
  CHECK(r.map == Approx(0.75));
}

TEST_CASE("distance matrix and summary", "[eval]") {
  const auto m = make_method("pos", PipelineConfig{});
  auto vec = [&](float v) { return std::vector<float>(m->dim(), v); };
  const std::vector<Sequence> clips = {Sequence::from({vec(0), vec(1)}),
                                       Sequence::from({vec(0), vec(0.9f), vec(1)}),
                                       Sequence::from({vec(3), vec(2)})};
  const auto d = distance_matrix(*m, clips, 0.0, 2);
  REQUIRE(d.size() == 3);
  CHECK(d[0][0] == 0.0);
  CHECK(d[0][2] == d[2][0]);
  CHECK(d[1][2] == Approx(sequence_distance(*m, clips[1], clips[2])));
  const std::vector<std::string> labels = {"hold", "hold", "pick_up"};
  const auto r = evaluate_distances("pos", d, labels);
  CHECK(r.classes[2].ap == Approx(1.0));
  const std::string dir = std::string(BISECTOR_TEST_TMP) + "/eval_out";
  std::filesystem::remove_all(dir);
  REQUIRE(write_eval_summary(dir, {r}, "tiny").ok());
  std::ifstream md(dir + "/summary.md");
  std::stringstream ss;
  ss << md.rdbuf();
  CHECK(ss.str().find("| pos | 3 | 1.000 |") != std::string::npos);
  CHECK(std::filesystem::file_size(dir + "/summary.json") > 100);
}

TEST_CASE("leave-one-subject-out: a query never sees its own subject", "[eval]") {
  // Subjects A: clips 0 (pick_up), 1 (pick_up), 2 (hold); B: 3 (pick_up), 4 (hold).
  const std::vector<std::string> labels = {"pick_up", "pick_up", "hold", "pick_up", "hold"};
  const std::vector<std::string> groups = {"A", "A", "A", "B", "B"};
  DistanceMatrix d(5, std::vector<double>(5, 1.0));
  auto set = [&](int i, int j, double v) { d[i][j] = d[j][i] = v; };
  set(0, 1, 0.01);  // the same subject's pick-up is nearest: leave-one-out would use it
  set(0, 4, 0.2), set(0, 3, 0.5);
  set(1, 3, 0.3), set(1, 4, 0.4);
  set(2, 4, 0.1), set(2, 3, 0.6);
  set(3, 4, 0.9);
  const auto loo = evaluate_distances("t", d, labels);
  CHECK(loo.classes[0].top1 == 3);  // 0 and 1 find each other first; 3 finds 1 first (0.3)
  const auto loso = evaluate_distances_grouped("t", d, labels, groups);
  // Query 0 ranks (B only) 4 (0.2), 3 (0.5): relevant 3 at rank 2 -> AP 1/2, top-1 wrong.
  // Query 1 ranks 3 (0.3), 4: AP 1, right. Query 3 ranks A's 1 (0.3), 0 (0.5), 2: AP 1, right.
  REQUIRE(loso.classes[0].queries == 3);
  CHECK(loso.classes[0].ap == Approx((0.5 + 1.0 + 1.0) / 3));
  CHECK(loso.classes[0].top1 == 2);
  // hold: query 2 ranks 4 first (AP 1); query 4 ranks A's 0 (0.2), 2 (0.1)... 2 is nearest: AP 1.
  CHECK(loso.classes[2].ap == Approx(1.0));
  CHECK(loso.top1 == 4);
  CHECK(loso.queries == 5);
}

TEST_CASE("cross-domain retrieval: queries from one set ranked against another", "[eval]") {
  // Queries q0 (pick_up), q1 (step_over), q2 (other: never a query); items: pick_up, step_over,
  // pick_up, other.
  const std::vector<std::string> q = {"pick_up", "step_over", "sit"};
  const std::vector<std::string> items = {"pick_up", "step_over", "pick_up", "other"};
  DistanceMatrix d = {{0.3, 0.2, 0.1, 0.9}, {0.5, 0.6, 0.7, 0.1}, {0.1, 0.1, 0.1, 0.1}};
  const auto r = evaluate_retrieval("t", d, q, items, [](size_t, size_t) { return false; });
  // q0 ranks 2 (hit), 1, 0 (hit): AP (1 + 2/3) / 2; q1 ranks 3, 0, 1 (hit): AP 1/3.
  CHECK(r.queries == 2);
  CHECK(r.classes[0].ap == Approx((1.0 + 2.0 / 3.0) / 2));
  CHECK(r.classes[0].top1 == 1);
  CHECK(r.classes[3].ap == Approx(1.0 / 3));
  CHECK(r.classes[3].top1 == 0);
  CHECK(r.map == Approx(((1.0 + 2.0 / 3.0) / 2 + 1.0 / 3) / 2));
  CHECK(r.top1 == 1);
}
