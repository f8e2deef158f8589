// libFuzzer target: arbitrary bytes through the Polhemus codec, split into reads at
// positions taken from the input, must never crash, hang or report impossible samples.
#include <bisector/drivers/polhemus/codec.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace bisector::drivers;
  polhemus::Codec codec;
  SampleBatch out;
  std::vector<polhemus::Reply> replies;
  // The first byte picks the read size, so records spanning reads get exercised.
  const size_t chunk = size > 0 ? 1 + data[0] % 64 : 1;
  double t = 0.0;
  for (size_t i = 1; i < size; i += chunk) {
    const size_t n = std::min(chunk, size - i);
    codec.feed({data + i, n}, (i % 3 == 0) ? NAN : (t += 0.004), out, &replies);
  }
  for (const auto& s : out.samples) {
    if (!s.position.allFinite() || std::abs(s.orientation.norm() - 1.0) > 1e-6) std::abort();
    if (s.sensor_id >= polhemus::kMaxStations) std::abort();
  }
  const auto& c = codec.counters();
  if (c.bytes_skipped > c.bytes) std::abort();
  return 0;
}
