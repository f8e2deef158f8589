// libFuzzer target: arbitrary bytes through the Flock of Birds codec, in reads of a size taken
// from the input, must give exactly what one read of the whole input gives, and only possible
// samples (positions within the range, unit quaternions on valid ones).
#include <bisector/drivers/flock/codec.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace bisector;
  using namespace bisector::drivers;
  if (size == 0) return 0;
  const bool group = data[0] & 1;
  const size_t chunk = 1 + (data[0] >> 1) % 32;
  const flock::FlockCodecOptions o{data[0] & 2 ? 144.0 : 36.0, group, 0, 100.0};
  flock::FlockCodec split(o), whole(o);
  SampleBatch a, b;
  for (size_t i = 1; i < size; i += chunk)
    split.feed({data + i, std::min(chunk, size - i)}, NAN, a);
  whole.feed({data + 1, size - 1}, NAN, b);
  if (a.samples.size() != b.samples.size() || a.events.size() != b.events.size()) std::abort();
  const double limit = o.range_inches * flock::kMetresPerInch;
  for (size_t k = 0; k < a.samples.size(); ++k) {
    const auto& s = a.samples[k];
    const auto& t = b.samples[k];
    if (s.position != t.position || s.sensor_id != t.sensor_id || s.frame_no != t.frame_no ||
        s.status != t.status)
      std::abort();
    if (!s.position.allFinite() || s.position.cwiseAbs().maxCoeff() > limit) std::abort();
    if (s.status == SensorStatus::ok && std::abs(s.orientation.norm() - 1.0) > 1e-9) std::abort();
    if (s.sensor_id >= flock::kMaxAddress) std::abort();
  }
  const auto& c = split.counters();
  if (c.bytes != size - 1 || c.bytes_skipped > c.bytes) std::abort();
  if (a.samples.size() + c.bad_address != c.records) std::abort();
  return 0;
}
