// End to end: a generated session replayed at factor 0 through the whole live pipeline
// (frame assembly, feature workers, key-frames, the key-frame aligning recognizer, sinks).
#include <bisector/pipeline/feature.h>
#include <bisector/pipeline/frame_assembly.h>
#include <bisector/recognizer/keyframes.h>
#include <bisector/recognizer/online_eval.h>
#include <bisector/live/pipeline.h>
#include <bisector/live/sinks.h>
#include <bisector/replay/replay_source.h>
#include <bisector/synth/generator.h>

#include "live_test_support.h"

#include <catch2/catch.hpp>

using namespace bisector;

namespace {

/// The clip's key-frames as `bisector index` takes them (§4.1 over its frames at the feature
/// rate): a template.
recognizer::Template template_of(const replay::Session& s, const PipelineConfig& cfg) {
  pipeline::FeatureEngine engine(s.rig, cfg);
  std::vector<pipeline::FrameFeature> frames;
  double last = -1e300;
  for (const RigFrame& f : pipeline::assemble_frames(s.samples, s.rig, cfg.live)) {
    if (f.time - last < 0.999 / cfg.live.feature_rate) continue;
    last = f.time;
    if (f.time < s.annotations.at(0).start || f.time > s.annotations.at(0).end) continue;
    auto ff = engine.compute(f);
    if (ff.valid) frames.push_back(std::move(ff));
  }
  const auto kr = recognizer::select_keyframes(
      static_cast<int>(frames.size()), std::vector<bool>(frames.size(), true),
      [&](int i, int j) { return pipeline::d_multi(frames[i], frames[j], cfg.feature); }, cfg.keyframes.threshold);
  recognizer::Template t;
  t.clip_id = 1;
  t.label = s.annotations.at(0).label;
  t.object = "box";
  for (int i : kr.indices) {
    t.keyframes.push_back(frames[i]);
    t.keyframe_times.push_back(frames[i].time);
  }
  t.start = s.annotations.at(0).start;
  t.end = s.annotations.at(0).end;
  return t;
}

}  // namespace

TEST_CASE("replay at factor 0 through the live pipeline: lossless, ordered, self-recognised") {
  auto session = test::make_clip("live_e2e");
  REQUIRE(session->annotations.size() == 1);
  PipelineConfig cfg = default_pipeline_config();
  cfg.live.feature_rate = 10.0;
  cfg.live.feature_threads = 2;
  auto tpl = template_of(*session, cfg);
  REQUIRE(tpl.keyframes.size() >= 2);

  replay::ReplayOptions ro;
  ro.factor = 0.0;
  replay::ReplaySource source(session, ro, "e2e");
  recognizer::RecognizerOptions rec_opts;
  rec_opts.min_duration = 0.0;
  recognizer::OnlineRecognizer rec({tpl}, {{tpl.label, 0.02}}, cfg, rec_opts);
  live::LiveOptions lo;
  lo.cfg = cfg;
  live::OnlinePipeline pipeline(source, session->rig, std::move(rec), lo);

  struct OrderSink : live::EventSink {
    std::vector<double> times;
    std::vector<recognizer::InteractionEvent> events;
    void on_event(const recognizer::InteractionEvent& e) override { events.push_back(e); }
    void on_feature(const pipeline::FrameFeature& f) override { times.push_back(f.time); }
  } sink;
  pipeline.add_sink(&sink);
  const auto c = pipeline.run();

  // Nothing is lost in replay: every sample is read, every kept frame gets its feature.
  CHECK(c.samples == session->samples.size());
  CHECK(c.dropped == 0);
  CHECK(c.features + c.decimated == c.frames);
  CHECK(c.features == sink.times.size());
  CHECK(std::is_sorted(sink.times.begin(), sink.times.end()));  // back in frame order
  CHECK(c.features > 10);

  // The clip's own key-frames as the only template: the replay recognises it, once.
  INFO("template key-frames " << tpl.keyframes.size() << ", stream key-frames " << c.keyframes
       << ", invalid features " << c.invalid_features);
  REQUIRE(sink.events.size() == 1);
  const recognizer::InteractionEvent& e = sink.events[0];
  INFO("event " << e.start_time << " - " << e.end_time << " distance " << e.distance << "; truth "
       << session->annotations[0].start << " - " << session->annotations[0].end << "; template key-frames at "
       << tpl.keyframe_times.front() << " .. " << tpl.keyframe_times.back());
  CHECK(e.label == tpl.label);
  CHECK(e.distance < 1e-6);  // the same frames: the template's key-frames are stream frames
  const auto& truth = session->annotations[0];
  CHECK(recognizer::interval_iou(e.start_time, e.end_time, truth.start, truth.end) > 0.8);
  CHECK(e.emitted_at - truth.end < 0.6);  // reported soon after the interaction ends
}
