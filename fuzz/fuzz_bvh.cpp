// libFuzzer target for the BVH parser: any bytes must give a clip or an Error with a line,
// never a crash, hang or unbounded allocation; parsed clips must survive forward kinematics.
#include <bisector/replay/bvh.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace bisector;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto r = replay::parse_bvh(text, "fuzz.bvh");
  if (!r.ok()) {
    if (!r.error().line) std::abort();  // every parse error must say where
    return 0;
  }
  const replay::BvhClip& clip = *r;
  if (clip.motion.size() !=
      static_cast<size_t>(clip.frame_count) * static_cast<size_t>(clip.skeleton.channel_count))
    std::abort();
  std::vector<Pose> g;
  replay::bvh_forward_kinematics(clip, -1, g);
  for (int f = 0; f < clip.frame_count && f < 8; ++f) {
    replay::bvh_forward_kinematics(clip, f, g);
    for (const Pose& p : g)
      if (std::abs(p.orientation.norm() - 1.0) > 1e-6) std::abort();
  }
  return 0;
}
