// SPRING subsequence DTW, the online recognizer's event grouping, and segment scoring.
#include <bisector/pipeline/bounded_queue.h>
#include <bisector/recognizer/online.h>
#include <bisector/recognizer/online_eval.h>

#include <catch2/catch.hpp>

#include <random>
#include <thread>

using namespace bisector;
using namespace bisector::recognizer;
using pipeline::FrameFeature;

namespace {

/// A valid feature whose every level and histogram puts its mass at a position given by `x`
/// in [0, 1): distances grow with |x - x'| (until the bins stop overlapping).
FrameFeature feat(double x, double time = 0.0) {
  FrameFeature f;
  f.valid = true;
  f.time = time;
  for (int r = 0; r < pipeline::kLevelCount; ++r) {
    const int n = pipeline::kLevelSizes[r];
    f.V[r].assign(n, 0.0f);
    const double p = x * (n - 1);
    const int i = static_cast<int>(p);
    const double w = p - i;
    f.V[r][i] += static_cast<float>(1 - w);
    if (i + 1 < n) f.V[r][i + 1] += static_cast<float>(w);
  }
  f.pfh.fill(0.0f);
  const double p = x * (pipeline::kPfhBins - 1);
  const int i = static_cast<int>(p);
  f.pfh[i] += static_cast<float>(1 - (p - i));
  if (i + 1 < pipeline::kPfhBins) f.pfh[i + 1] += static_cast<float>(p - i);
  return f;
}

double dtw_full(const std::vector<FrameFeature>& a, const std::vector<FrameFeature>& b, const FeatureConfig& cfg) {
  const size_t n = a.size(), m = b.size();
  std::vector<std::vector<double>> D(n + 1, std::vector<double>(m + 1, 1e300));
  D[0][0] = 0;
  for (size_t i = 1; i <= n; ++i)
    for (size_t j = 1; j <= m; ++j)
      D[i][j] = pipeline::frame_distance(a[i - 1], b[j - 1], cfg) +
                std::min({D[i - 1][j - 1], D[i - 1][j], D[i][j - 1]});
  return D[n][m];
}

}  // namespace

TEST_CASE("subsequence distance equals the brute-force minimum over all stream windows") {
  FeatureConfig cfg;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 0.999);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<FrameFeature> stream, tpl;
    for (int i = 0; i < 12; ++i) stream.push_back(feat(u(rng)));
    for (int i = 0; i < 4; ++i) tpl.push_back(feat(u(rng)));
    double brute = 1e300;
    for (size_t s = 0; s < stream.size(); ++s)
      for (size_t e = s + 1; e <= stream.size(); ++e)
        brute = std::min(brute, dtw_full({stream.begin() + s, stream.begin() + e}, tpl, cfg));
    CHECK(subsequence_distance(stream, tpl, cfg) * tpl.size() == Approx(brute).epsilon(1e-9));
  }
}

TEST_CASE("SPRING reports an embedded template once, with its start and end") {
  FeatureConfig cfg;
  Template tpl{1, "pick_up", "box", {feat(0.1), feat(0.3), feat(0.5), feat(0.7)}};
  SpringMatcher m(&tpl, 0.01);
  std::vector<FrameFeature> stream = {feat(0.95), feat(0.9), feat(0.1), feat(0.3), feat(0.31),
                                      feat(0.5), feat(0.7), feat(0.95), feat(0.9), feat(0.92)};
  std::vector<SpringMatcher::Match> found;
  std::vector<double> cost(tpl.keyframes.size());
  for (size_t t = 0; t < stream.size(); ++t) {
    for (size_t i = 0; i < cost.size(); ++i) cost[i] = pipeline::frame_distance(stream[t], tpl.keyframes[i], cfg);
    if (auto r = m.step(t, cost)) found.push_back(*r);
  }
  if (auto r = m.flush()) found.push_back(*r);
  REQUIRE(found.size() == 1);
  CHECK(found[0].start == 2);
  CHECK(found[0].end == 6);
  CHECK(found[0].distance < 0.01);
}

TEST_CASE("the online recognizer emits one event of the matching class and ignores the rest") {
  PipelineConfig cfg;
  cfg.keyframes.threshold = 0.01;
  std::vector<Template> tpls = {
      {1, "pick_up", "box", {feat(0.1), feat(0.3), feat(0.5), feat(0.7)}},
      {2, "pick_up", "box", {feat(0.12), feat(0.32), feat(0.52), feat(0.72)}},
      {3, "put_down", "box", {feat(0.7), feat(0.5), feat(0.3), feat(0.1)}},
  };
  std::map<std::string, double> thr = {{"pick_up", 0.01}, {"put_down", 0.01}};
  RecognizerOptions ro;
  ro.min_duration = 0.2;
  OnlineRecognizer rec(tpls, thr, cfg, ro);
  std::vector<InteractionEvent> events;
  double t = 0;
  auto feed = [&](double x, double dur) {
    for (double e = t + dur; t < e; t += 0.05)
      for (auto& ev : rec.push(feat(x, t))) events.push_back(ev);
  };
  feed(0.95, 1.0);  // idle far from both templates
  feed(0.1, 0.2);
  feed(0.3, 0.2);
  feed(0.5, 0.2);
  feed(0.7, 0.2);
  feed(0.95, 1.5);  // idle: the match becomes final
  for (auto& ev : rec.finish()) events.push_back(ev);
  REQUIRE(events.size() == 1);
  CHECK(events[0].label == "pick_up");
  CHECK(events[0].start_time == Approx(1.0).margin(0.06));
  CHECK(events[0].end_time == Approx(1.6).margin(0.06));
  CHECK(events[0].emitted_at < 2.4);  // soon after the end, not at the end of the stream
  CHECK(events[0].score < 1.0);
}

TEST_CASE("class thresholds come from within-class nearest neighbours") {
  FeatureConfig cfg;
  std::vector<Template> tpls = {
      {1, "a", "", {feat(0.1), feat(0.2)}},
      {2, "a", "", {feat(0.11), feat(0.21)}},
      {3, "b", "", {feat(0.8), feat(0.6)}},
  };
  auto thr = class_thresholds(tpls, cfg, 1.0);
  REQUIRE(thr.count("a"));
  CHECK_FALSE(thr.count("b"));  // one clip: no threshold, never emitted
  CHECK(thr["a"] == Approx(subsequence_distance(tpls[0].keyframes, tpls[1].keyframes, cfg)).epsilon(0.5));
  CHECK(thr["a"] > 0);
}

TEST_CASE("incremental key-frames skip near-duplicates and invalid frames") {
  KeyframeConfig k;
  k.threshold = 0.01;
  FeatureConfig f;
  OnlineKeyframes kf(k, f, 10.0);
  int n = 0;
  for (double x : {0.1, 0.1, 0.1, 0.5, 0.5, 0.1, 0.9})
    if (kf.push(feat(x))) ++n;
  FrameFeature bad;
  CHECK_FALSE(kf.push(bad));
  CHECK(n == 3);
  CHECK(kf.invalid() == 1);
}

TEST_CASE("segment scoring: IoU >= 0.5 and same class, one to one") {
  std::vector<TruthSegment> truth = {{"pick_up", 1, 3}, {"put_down", 5, 7}, {"other", 8, 9}};
  auto ev = [](std::string l, double a, double b, double at) {
    InteractionEvent e;
    e.label = std::move(l);
    e.start_time = a;
    e.end_time = b;
    e.emitted_at = at;
    return e;
  };
  auto s = score_events({ev("pick_up", 1.2, 3.1, 3.4), ev("pick_up", 1.1, 3.0, 3.5), ev("hold", 5, 7, 7.2)}, truth);
  CHECK(s.tp == 1);
  CHECK(s.fp == 2);
  CHECK(s.fn == 1);
  CHECK(s.precision == Approx(1.0 / 3));
  CHECK(s.recall == Approx(0.5));
  CHECK(s.median_latency == Approx(0.5));  // the best-IoU event (1.1-3.0) wins, emitted at 3.5
  CHECK(interval_iou(0, 2, 1, 3) == Approx(1.0 / 3));
}

TEST_CASE("bounded queue: waiting producer is lossless, live producer drops the oldest") {
  pipeline::BoundedQueue<int> lossless(2, pipeline::Backpressure::wait);
  std::thread producer([&] {
    for (int i = 0; i < 100; ++i) lossless.push(i);
    lossless.close();
  });
  std::vector<int> got;
  while (!lossless.closed_and_empty())
    if (auto v = lossless.pop(std::chrono::milliseconds(10))) got.push_back(*v);
  producer.join();
  REQUIRE(got.size() == 100);
  for (int i = 0; i < 100; ++i) CHECK(got[i] == i);

  pipeline::BoundedQueue<int> live(3, pipeline::Backpressure::drop_oldest);
  for (int i = 0; i < 10; ++i) live.push(i);
  CHECK(live.dropped() == 7);
  CHECK(*live.pop(std::chrono::milliseconds(0)) == 7);
}
