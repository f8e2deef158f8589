// Key-frame alignment against the stream, the online recognizer's events, and segment scoring.
#include <bisector/recognizer/online.h>
#include <bisector/recognizer/online_eval.h>

#include "online_test_support.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <random>

using namespace bisector;
using namespace bisector::recognizer;
using pipeline::FrameFeature;
using test::feat;
using test::tpl_of;

namespace {

/// Brute force: every assignment of template key-frames to stream frames, in order, within
/// the aligner's gap bounds; the best mean cost.
double brute_align(const Template& tpl, const std::vector<FrameFeature>& stream, const std::vector<double>& times,
                   const FeatureConfig& cfg, const AlignOptions& o) {
  const size_t m = tpl.keyframes.size();
  double best = 1e300;
  std::vector<size_t> idx(m, 0);
  std::function<void(size_t, double)> rec = [&](size_t i, double acc) {
    if (i == m) {
      best = std::min(best, acc / static_cast<double>(m));
      return;
    }
    for (size_t t = i == 0 ? 0 : idx[i - 1]; t < stream.size(); ++t) {
      if (i > 0) {
        const double g = tpl.keyframe_times[i] - tpl.keyframe_times[i - 1];
        const double dt = times[t] - times[idx[i - 1]];
        if (dt < std::max(0.0, g * o.min_stretch - o.slack) || dt > g * o.max_stretch + o.slack) continue;
      }
      idx[i] = t;
      rec(i + 1, acc + pipeline::frame_distance(stream[t], tpl.keyframes[i], cfg));
    }
  };
  rec(0, 0.0);
  return best;
}

}  // namespace

TEST_CASE("the aligner's distance equals the brute-force best ordered assignment within the gap bounds") {
  FeatureConfig cfg;
  AlignOptions o;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 0.999), gap(0.05, 0.4);
  int finite = 0;
  for (int trial = 0; trial < 30; ++trial) {
    std::vector<FrameFeature> stream;
    std::vector<double> times;
    double t = 0;
    for (int i = 0; i < 14; ++i) {
      stream.push_back(feat(u(rng)));
      times.push_back(t);
      t += gap(rng);
    }
    Template tpl = tpl_of(1, "a", {u(rng), u(rng), u(rng), u(rng)}, 0.0, 0.2 + 0.8 * u(rng));
    const double brute = brute_align(tpl, stream, times, cfg, o);
    const double fast = aligned_distance(tpl, stream, times, cfg, o);
    if (brute > 1e299) {
      CHECK(std::isinf(fast));
    } else {
      ++finite;
      CHECK(fast == Approx(brute).epsilon(1e-9));
    }
  }
  CHECK(finite > 20);
}

TEST_CASE("the aligner finds a template played slower, with its time extent") {
  FeatureConfig cfg;
  Template tpl = tpl_of(1, "pick_up", {0.1, 0.3, 0.5, 0.7}, 10.0, 0.5);  // key-frames 10.0 .. 11.5 s
  KeyframeAligner al(&tpl);
  // Idle, then the template at 1.4x its duration from 3.0 s (key-frames at 3.0, 3.7, 4.4, 5.1).
  std::vector<std::pair<double, double>> stream;  // time, x
  for (double t = 0; t < 3.0 - 1e-9; t += 0.1) stream.push_back({t, 0.95});
  for (double t = 3.0; t < 5.15; t += 0.1) stream.push_back({t, 0.1 + 0.6 * (t - 3.0) / 2.1});
  for (double t = 5.2; t < 7.0; t += 0.1) stream.push_back({t, 0.95});
  std::optional<KeyframeAligner::Alignment> best;
  std::vector<double> cost(4);
  for (auto [t, x] : stream) {
    for (size_t i = 0; i < 4; ++i) cost[i] = pipeline::frame_distance(feat(x, t), tpl.keyframes[i], cfg);
    if (auto a = al.push(t, cost); a && (!best || a->distance < best->distance)) best = a;
  }
  REQUIRE(best);
  CHECK(best->distance < 1e-3);
  CHECK(best->first_time == Approx(3.0).margin(0.06));
  CHECK(best->last_time == Approx(5.1).margin(0.06));
  // The template's margins (0.2 s before, 0.3 s after its key-frames), stretched 1.4x.
  CHECK(best->start == Approx(3.0 - 0.2 * 1.4).margin(0.1));
  CHECK(best->end == Approx(5.1 + 0.3 * 1.4).margin(0.1));
}

TEST_CASE("the online recognizer emits one event of the matching class, not the reversed one") {
  PipelineConfig cfg;
  cfg.keyframes.threshold = 0.01;
  std::vector<Template> tpls = {
      tpl_of(1, "pick_up", {0.1, 0.3, 0.5, 0.7}, 0.0, 0.2),
      tpl_of(2, "pick_up", {0.12, 0.32, 0.52, 0.72}, 0.0, 0.2),
      tpl_of(3, "put_down", {0.7, 0.5, 0.3, 0.1}, 0.0, 0.2),
  };
  std::map<std::string, double> thr = {{"pick_up", 0.01}, {"put_down", 0.01}};
  RecognizerOptions ro;
  ro.min_duration = 0.2;
  ro.align.stretch_penalty = 0.002;  // among equally good alignments, the clip's own pace
  OnlineRecognizer rec(tpls, thr, cfg, ro);
  std::vector<InteractionEvent> events;
  double t = 0;
  auto feed = [&](double x, double dur) {
    for (double e = t + dur; t < e - 1e-9; t += 0.05)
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
  CHECK(events[0].start_time == Approx(1.0 - 0.2).margin(0.15));
  CHECK(events[0].end_time == Approx(1.6 + 0.3).margin(0.15));
  CHECK(events[0].emitted_at < 2.4);  // soon after the end, not at the end of the stream
  CHECK(events[0].score < 1.0);
  CHECK_FALSE(events[0].keyframes.empty());
}

TEST_CASE("the provisional label names the ongoing interaction before its event is final") {
  PipelineConfig cfg;
  cfg.keyframes.threshold = 0.01;
  std::vector<Template> tpls = {
      tpl_of(1, "pick_up", {0.1, 0.3, 0.5, 0.7}, 0.0, 0.2),
      tpl_of(3, "put_down", {0.7, 0.5, 0.3, 0.1}, 0.0, 0.2),
  };
  std::map<std::string, double> thr = {{"pick_up", 0.01}, {"put_down", 0.01}};
  RecognizerOptions ro;
  ro.min_duration = 0.2;
  ro.provisional_limit = 2.0;
  OnlineRecognizer rec(tpls, thr, cfg, ro);
  std::vector<ProvisionalLabel> changes;
  std::vector<InteractionEvent> events;
  double t = 0;
  auto feed = [&](double x, double dur) {
    for (double e = t + dur; t < e - 1e-9; t += 0.05) {
      for (auto& ev : rec.push(feat(x, t))) events.push_back(ev);
      for (auto& p : rec.take_provisional()) changes.push_back(p);
    }
  };
  feed(0.95, 1.0);  // idle, far from both: no provisional label
  CHECK(changes.empty());
  CHECK(rec.provisional().label.empty());
  feed(0.1, 0.2);
  feed(0.3, 0.2);
  feed(0.5, 0.2);
  feed(0.7, 0.2);
  // By the end of the motion the label is pick_up, before the event (which waits to settle).
  CHECK(events.empty());
  CHECK(rec.provisional().label == "pick_up");
  REQUIRE_FALSE(changes.empty());
  CHECK(changes.back().label == "pick_up");
  CHECK(changes.back().time > 1.0);
  CHECK(changes.back().time <= 1.6 + 1e-9);  // at the latest when the motion's last phase begins
  feed(0.95, 1.5);  // idle again: the label is withdrawn (an empty change), the event final
  for (auto& ev : rec.finish()) events.push_back(ev);
  REQUIRE(events.size() == 1);
  CHECK(changes.back().label.empty());
  // Changes are in time order, and each differs from the one before.
  for (size_t i = 1; i < changes.size(); ++i) {
    CHECK(changes[i].time >= changes[i - 1].time);
    CHECK(changes[i].label != changes[i - 1].label);
  }
  // Early recognition over them: half-way through a true segment of 1.0-2.4 s is 1.7 s, inside
  // the motion's last phase: right for a pick-up there, wrong for a put-down.
  const auto early = score_early(changes, {{"pick_up", 1.0, 2.4}, {"put_down", 1.0, 2.4}}, 0.5);
  CHECK(early.segments == 2);
  CHECK(early.right == 1);
  CHECK(early.per_class.at("pick_up").tp == 1);
  CHECK(early.per_class.at("put_down").fn == 1);
}

TEST_CASE("class candidates: every class with a threshold, its best template's alignment now") {
  PipelineConfig cfg;
  cfg.keyframes.threshold = 0.01;
  std::vector<Template> tpls = {
      tpl_of(1, "pick_up", {0.1, 0.3, 0.5, 0.7}, 0.0, 0.2),
      tpl_of(2, "pick_up", {0.15, 0.35, 0.55, 0.75}, 0.0, 0.2),
      tpl_of(3, "put_down", {0.7, 0.5, 0.3, 0.1}, 0.0, 0.2),
  };
  std::map<std::string, double> thr = {{"pick_up", 0.01}, {"put_down", 0.02}, {"step_over", 0.05}};
  tpls.push_back(tpl_of(4, "push", {0.2, 0.4}, 0.0, 0.2));  // a class without a threshold
  OnlineRecognizer rec(tpls, thr, cfg, {});
  auto before = rec.class_candidates();
  REQUIRE(before.size() == 3);  // the thresholded classes, in label order; push never shows
  CHECK(before[0].label == "pick_up");
  CHECK(before[1].label == "put_down");
  CHECK(before[2].label == "step_over");
  for (const auto& c : before) CHECK(std::isinf(c.score));  // nothing aligned yet
  CHECK(before[1].threshold == 0.02);
  CHECK(before[2].threshold == 0.05);  // no templates: always +inf, its threshold still shown
  double t = 0;
  auto feed = [&](double x, double dur) {
    for (double e = t + dur; t < e - 1e-9; t += 0.05) rec.push(feat(x, t));
  };
  feed(0.95, 1.0);
  feed(0.1, 0.2);
  feed(0.3, 0.2);
  feed(0.5, 0.2);
  feed(0.7, 0.2);
  const auto now = rec.class_candidates();
  REQUIRE(now.size() == 3);
  // pick_up: its better template (clip 1, the exact one), under its threshold; it is also the
  // overall best candidate. put_down aligns too, but far above its threshold.
  CHECK(now[0].clip == 1);
  CHECK(now[0].score < 1.0);
  CHECK(now[0].distance() == Approx(now[0].score * 0.01));
  const auto best = rec.best_candidate();
  REQUIRE(best);
  CHECK(best->label == "pick_up");
  CHECK(best->score == now[0].score);
  CHECK(now[1].clip == 3);
  CHECK(now[1].score > now[0].score);
  CHECK(std::isinf(now[2].score));
}

TEST_CASE("the online recognizer reports each occurrence once, however many templates match it") {
  PipelineConfig cfg;
  cfg.keyframes.threshold = 0.01;
  std::vector<Template> tpls;
  for (int k = 0; k < 4; ++k) tpls.push_back(tpl_of(k + 1, "hold", {0.4 + 0.01 * k, 0.45 + 0.01 * k}, 0.0, 0.5));
  RecognizerOptions ro;
  ro.min_duration = 0.2;
  OnlineRecognizer rec(tpls, {{"hold", 0.02}}, cfg, ro);
  std::vector<InteractionEvent> events;
  double t = 0;
  auto feed = [&](double x0, double x1, double dur) {
    for (double s = t, e = t + dur; t < e - 1e-9; t += 0.05)
      for (auto& ev : rec.push(feat(x0 + (x1 - x0) * (t - s) / dur, t))) events.push_back(ev);
  };
  feed(0.95, 0.95, 1.0);
  feed(0.4, 0.47, 1.0);  // one occurrence
  feed(0.95, 0.95, 2.0);
  feed(0.4, 0.47, 1.2);  // another
  feed(0.95, 0.95, 2.0);
  for (auto& ev : rec.finish()) events.push_back(ev);
  REQUIRE(events.size() == 2);
  CHECK(events[0].end_time < events[1].start_time);
  CHECK(events[0].start_time == Approx(1.0).margin(0.5));
  CHECK(events[1].start_time == Approx(4.0).margin(0.5));
}

TEST_CASE("class thresholds lie between a class's spread and its nearest other class") {
  FeatureConfig cfg;
  std::vector<Template> tpls = {
      tpl_of(1, "a", {0.1, 0.2}), tpl_of(2, "a", {0.11, 0.21}), tpl_of(3, "a", {0.13, 0.22}),
      tpl_of(4, "b", {0.8, 0.6}), tpl_of(5, "c", {0.5, 0.5}),
  };
  auto thr = class_thresholds(tpls, cfg, 1.0);
  REQUIRE(thr.count("a"));
  CHECK_FALSE(thr.count("b"));  // one clip: no threshold, never emitted
  double within = 0, between = 1e300;
  for (int i = 0; i < 3; ++i) {
    double w = 1e300;
    for (int j = 0; j < 3; ++j)
      if (i != j) w = std::min(w, aligned_distance(tpls[i], tpls[j].keyframes, tpls[j].keyframe_times, cfg));
    within = std::max(within, w);  // quantile 1: the largest
    for (int j = 3; j < 5; ++j)
      between = std::min(between, aligned_distance(tpls[i], tpls[j].keyframes, tpls[j].keyframe_times, cfg));
  }
  REQUIRE(between > within);
  CHECK(thr["a"] == Approx(std::sqrt(within * between)).epsilon(1e-9));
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

