// What the live-pipeline integration tests share: a generated clip and a bounded run.
#pragma once

#include <bisector/live/pipeline.h>
#include <bisector/synth/generator.h>

#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>
#include <future>
#include <memory>
#include <string>
#include <thread>

namespace bisector::test {

/// A generated pick-up of a box at 30 Hz (about 5 s, 16 sensors).
inline std::shared_ptr<const replay::Session> make_clip(const std::string& id) {
  synth::ClipSpec spec;
  spec.id = id;
  spec.cls = synth::InteractionClass::pick_up;
  spec.object = "box";
  spec.variant = synth::variants_for(spec.object, spec.cls).front();
  spec.rate = 30.0;
  return std::make_shared<const replay::Session>(synth::generate_clip(spec));
}

/// Runs the pipeline on a thread; a run that does not end within `limit` is a hang: the test
/// fails and the process ends at once (joining a hung run would wait forever). Returns the
/// error the run ended with, empty if none.
inline std::string run_bounded(live::OnlinePipeline& p, std::chrono::seconds limit) {
  auto done = std::make_shared<std::promise<std::string>>();
  auto result = done->get_future();
  std::thread t([&p, done] {
    try {
      p.run();
      done->set_value("");
    } catch (const std::exception& e) {
      done->set_value(e.what());
    }
  });
  if (result.wait_for(limit) != std::future_status::ready) {
    std::fprintf(stderr, "FAILED: the live pipeline did not end within %lld s after a fault (a hang)\n",
                 static_cast<long long>(limit.count()));
    std::fflush(stderr);
    std::_Exit(3);
  }
  t.join();
  return result.get();
}

}  // namespace bisector::test
