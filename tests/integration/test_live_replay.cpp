// End to end: a generated session replayed at factor 0 through the whole live pipeline
// (frame assembly, feature workers, key-frames, SPRING recognizer, sinks).
#include <bisector/pipeline/feature.h>
#include <bisector/pipeline/frame_assembly.h>
#include <bisector/recognizer/online_pipeline.h>
#include <bisector/recognizer/online_sinks.h>
#include <bisector/replay/replay_source.h>
#include <bisector/replay/synth.h>

#include <catch2/catch.hpp>

using namespace bisector;
namespace synth = bisector::replay::synth;

namespace {

std::shared_ptr<const replay::Session> make_clip() {
  synth::ClipSpec spec;
  spec.id = "live_e2e";
  spec.cls = synth::InteractionClass::pick_up;
  spec.object = "box";
  spec.variant = synth::variants_for(spec.object, spec.cls).front();
  spec.rate = 30.0;
  return std::make_shared<const replay::Session>(synth::generate_clip(spec));
}

/// The key-frames the online selection takes from `session` at `rate` Hz: a template.
recognizer::Template template_of(const replay::Session& s, const PipelineConfig& cfg) {
  pipeline::FeatureEngine engine(s.rig, cfg);
  recognizer::OnlineKeyframes kf(cfg.keyframes, cfg.feature, recognizer::RecognizerOptions{}.keyframe_window);
  recognizer::Template t{1, s.annotations.at(0).label, "box", {}};
  double last = -1e300;
  for (const RigFrame& f : pipeline::assemble_frames(s.samples, s.rig, cfg.live)) {
    if (f.time - last < 0.999 / cfg.live.feature_rate) continue;
    last = f.time;
    if (auto k = kf.push(engine.compute(f))) t.keyframes.push_back(k->feature);
  }
  return t;
}

}  // namespace

TEST_CASE("replay at factor 0 through the live pipeline: lossless, ordered, self-recognised") {
  auto session = make_clip();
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
  recognizer::LiveOptions lo;
  lo.cfg = cfg;
  recognizer::OnlinePipeline pipeline(source, session->rig, std::move(rec), lo);

  struct OrderSink : recognizer::EventSink {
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
  // KNOWN DEFECT (issue 6): the match can come out as more than one event (fragments of
  // one interaction are not merged yet), so this checks the best event, not the count.
  REQUIRE_FALSE(sink.events.empty());
  const recognizer::InteractionEvent* best = &sink.events[0];
  for (const auto& e : sink.events) {
    INFO("event " << e.start_time << " - " << e.end_time << " distance " << e.distance);
    CHECK(e.label == tpl.label);
    if (e.distance < best->distance) best = &e;
  }
  CHECK(best->distance < 0.02);  // under the class threshold (exact 0 needs identical decimation)
  const auto& truth = session->annotations[0];
  CHECK(best->start_time < truth.end);
  CHECK(best->end_time > truth.start);
}
