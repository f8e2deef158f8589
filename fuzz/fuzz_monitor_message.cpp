// libFuzzer target: the monitor's decoders of what crosses its socket: binary frames
// (decode_binary), the page's JSON messages (parse_client_message) and the review's commands
// (the bodies of /api/promote and /api/reject). A decoded binary frame must encode back to the
// same bytes.
#include <bisector/monitor/protocol.h>

#include <cstdint>
#include <cstdlib>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  (void)bisector::monitor::parse_client_message(in);
  (void)bisector::monitor::parse_promote_request(in);
  if (auto r = bisector::monitor::parse_reject_request(in); r.ok()) {
    // What passes is what the database and a terminal (db list-log) may be given.
    if (r->id < 1 || r->reason.size() > bisector::monitor::kMaxReasonBytes) std::abort();
    for (unsigned char c : r->reason)
      if (c < 0x20 || c == 0x7f) std::abort();
  }
  auto m = bisector::monitor::decode_binary(in);
  if (m.ok()) {
    const std::string again = std::visit([](const auto& v) { return bisector::monitor::encode(v); }, *m);
    // Poses frames with a missing part keep their bytes too: the encoding is exact.
    if (std::string_view(again) != in) std::abort();
  }
  return 0;
}
