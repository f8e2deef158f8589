// libFuzzer target: the input as a sequence of 12-byte CAN frames (u16 id with flag bits,
// u8 dlc, 8 data bytes, u8 spare) through the hub codec: no crash, no unpaired sample.
#include <bisector/drivers/canhub/codec.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace bisector::drivers;
  canhub::HubCodec codec;
  SampleBatch out;
  for (size_t i = 0; i + 12 <= size; i += 12) {
    canhub::CanFrame f;
    const uint16_t raw = static_cast<uint16_t>(data[i] | (data[i + 1] << 8));
    f.id = raw & 0x7ff;
    f.rtr = raw & 0x800;
    f.error = raw & 0x1000;
    f.extended = raw & 0x2000;
    f.dlc = data[i + 2] % 9;
    std::memcpy(f.data.data(), data + i + 3, 8);
    codec.feed(f, (i / 12) % 5 == 0 ? NAN : i * 1e-4, out);
  }
  codec.flush(out);
  for (const auto& s : out.samples) {
    if (s.sensor_id >= canhub::kMaxSensors) std::abort();
    if (!s.position.allFinite() || std::abs(s.orientation.norm() - 1.0) > 1e-6) std::abort();
    if (std::abs(s.position.maxCoeff()) > 3.3 || std::abs(s.position.minCoeff()) > 3.3)
      std::abort();
  }
  const auto& c = codec.counters();
  if (c.samples + c.missing != out.samples.size()) std::abort();
  return 0;
}
