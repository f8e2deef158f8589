// The streaming key-frame selection (OnlineKeyframes: a frame farther than the threshold from
// every recent key-frame becomes one) against the offline one of §4.1 (the two most distant
// frames, then farthest-point insertion while the farthest exceeds the threshold), on clips of
// the synthetic dataset: both cover the clip's frames at the same radius, so their counts must
// be comparable (docs/online.md, "Incremental key-frames").
#include <bisector/pipeline/feature.h>
#include <bisector/pipeline/frame_assembly.h>
#include <bisector/recognizer/keyframes.h>
#include <bisector/recognizer/online.h>
#include <bisector/synth/generator.h>

#include <catch2/catch.hpp>

#include <cstdio>
#include <map>

using namespace bisector;

TEST_CASE("incremental and offline key-frame selections give comparable counts on dataset clips",
          "[keyframes]") {
  const PipelineConfig cfg = default_pipeline_config();
  const double rate = 10.0;  // the rate the clips are indexed and the stream is matched at
  // Two clips of each class (and two distractors), spread over the 185-clip table.
  std::map<synth::InteractionClass, int> taken;
  std::vector<synth::ClipSpec> specs;
  for (const auto& s : synth::default_dataset_specs(1, 185, 30.0))
    if (s.id.back() % 3 == 0 && taken[s.cls]++ < 2) specs.push_back(s);
  REQUIRE(specs.size() >= 8);

  int offline_total = 0, streaming_total = 0, streaming_window_total = 0;
  for (const auto& spec : specs) {
    const replay::Session s = synth::generate_clip(spec);
    pipeline::FeatureEngine engine(s.rig, cfg);
    std::vector<pipeline::FrameFeature> frames;
    double last = -1e300;
    for (const RigFrame& f : pipeline::assemble_frames(s.samples, s.rig, cfg.live)) {
      if (f.time - last < 0.999 / rate) continue;
      last = f.time;
      if (f.time < s.annotations.at(0).start || f.time > s.annotations.at(0).end) continue;
      frames.push_back(engine.compute(f));
    }
    std::vector<bool> valid;
    for (const auto& f : frames) valid.push_back(f.valid);
    const auto offline = recognizer::select_keyframes(
        static_cast<int>(frames.size()), valid,
        [&](int i, int j) { return pipeline::d_multi(frames[i], frames[j], cfg.feature); },
        cfg.keyframes.threshold);
    // The live recognizer's window (4 s) and one covering the whole clip.
    recognizer::OnlineKeyframes live(cfg.keyframes, cfg.feature, 4.0), whole(cfg.keyframes, cfg.feature, 1e9);
    int n_live = 0, n_whole = 0;
    for (const auto& f : frames) {
      n_live += live.push(f).has_value();
      n_whole += whole.push(f).has_value();
    }
    const int n_off = static_cast<int>(offline.indices.size());
    std::printf("%s %-9s %-10s %3zu frames: offline %d, streaming %d (4 s window %d)\n", spec.id.c_str(),
                std::string(synth::class_label(spec.cls)).c_str(), spec.object.c_str(), frames.size(),
                n_off, n_whole, n_live);
    REQUIRE(n_off >= 1);
    // Both are covers of the same frames at the same radius; per clip within a factor 2 (+1).
    CHECK(n_whole <= 2 * n_off + 1);
    CHECK(n_off <= 2 * n_whole + 1);
    offline_total += n_off;
    streaming_total += n_whole;
    streaming_window_total += n_live;
  }
  std::printf("total: offline %d, streaming %d (4 s window %d)\n", offline_total, streaming_total,
              streaming_window_total);
  // Over the clips: within 50% of each other.
  CHECK(streaming_total <= 1.5 * offline_total);
  CHECK(streaming_total >= offline_total / 1.5);
}
