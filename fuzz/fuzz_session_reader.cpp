// libFuzzer target for the session reader: any bytes must give either a hard error with an
// offset, or a session whose damage (if any) lies inside the input; never a crash or a hang.
// Also drives the streaming reader with and without sample decoding, which must agree.
#include <bisector/replay/session.h>

#include <zlib.h>

#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

using namespace bisector::replay;

namespace {

uint32_t get32(const std::string& b, size_t at) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= uint32_t(uint8_t(b[at + i])) << (8 * i);
  return v;
}
void put32(std::string& b, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = char(v >> (8 * i));
}
uint32_t crc(const std::string& b, size_t at, size_t n) {
  return uint32_t(crc32(0, reinterpret_cast<const Bytef*>(b.data() + at), uInt(n)));
}

// A copy of the input with every CRC recomputed (per docs/session-format.md), so that the
// fuzzer's mutations reach the header, TOML and record decoders instead of stopping at the
// first CRC check.
std::string with_fixed_crcs(std::string b) {
  if (b.size() < 20) return b;
  const uint64_t h = get32(b, 12);
  if (20 + h > b.size()) return b;
  put32(b, 16, crc(b, 20, size_t(h)));
  for (uint64_t pos = 20 + h; pos + 12 <= b.size();) {
    const uint64_t len = get32(b, size_t(pos + 4));
    if (pos + 12 + len > b.size()) break;
    std::string covered = b.substr(size_t(pos), 8) + b.substr(size_t(pos + 12), size_t(len));
    put32(b, size_t(pos + 8), crc(covered, 0, covered.size()));
    pos += 12 + len;
  }
  return b;
}

void check(std::string_view bytes) {
  const size_t size = bytes.size();
  auto rs = read_session_from_memory(bytes, "fuzz");
  if (!rs.ok()) {
    // Every hard error but "cannot open" names an offset inside the input.
    if (!rs.error().offset || *rs.error().offset > size) std::abort();
    return;
  }
  if (rs->damage && rs->damage->offset >= size) std::abort();

  // The streaming reader, decoding and scanning, must see the same records and stop at the
  // same place as the whole-file read.
  for (bool decode : {true, false}) {
    auto r = SessionReader::from_memory(bytes, "fuzz");
    if (!r.ok()) std::abort();
    SessionRecord rec;
    uint64_t samples = 0, records = 0;
    while ((*r)->next(rec, decode)) {
      ++records;
      samples += rec.samples.size();
      if (rec.offset + rec.size > size) std::abort();
    }
    if (decode && samples != rs->session.samples.size()) std::abort();
    if (bool((*r)->damage()) != bool(rs->damage)) std::abort();
    if (rs->damage && (*r)->damage()->offset != rs->damage->offset) std::abort();
    (void)records;
  }
  (void)summarize(rs->session);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string raw(reinterpret_cast<const char*>(data), size);
  check(raw);
  check(with_fixed_crcs(raw));
  return 0;
}
