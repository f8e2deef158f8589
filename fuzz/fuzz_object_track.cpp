// libFuzzer target for the object track CSV of `import bvh --object-track` (what `bisector prop`
// writes) and the --label spec: any bytes give a track or an Error naming the file and line, never a crash;
// every pose of a parsed track is finite with a unit quaternion, every frame in range.
#include <bisector/replay/bvh_import.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace bisector;
  const std::string text(reinterpret_cast<const char*>(data), size);
  constexpr int kFrames = 1000;
  auto t = replay::parse_object_track(text, "fuzz.csv", kFrames);
  if (!t.ok()) {
    // Every error names the file, and its line unless there is no header row at all.
    if (t.error().where != "fuzz.csv") std::abort();
    if (!t.error().line && t.error().message.find("no header") == std::string::npos) std::abort();
  } else {
    for (const auto& [frame, pose] : t->poses) {
      if (frame < 0 || frame >= kFrames) std::abort();
      if (!pose.finite() || std::abs(pose.orientation.norm() - 1.0) > 1e-9) std::abort();
    }
  }
  // The same bytes as a --label value.
  auto l = replay::parse_bvh_label(text.substr(0, 64), kFrames);
  if (l.ok() && (l->first < 0 || l->last >= kFrames || l->first > l->last)) std::abort();
  return 0;
}
