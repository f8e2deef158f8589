// libFuzzer target: the candump line parser on arbitrary text; every accepted line must
// format back to a line that parses to the same record.
#include <bisector/drivers/canhub/candump.h>

#include <cstdint>
#include <cstdlib>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace bisector::drivers::canhub;
  std::string_view text(reinterpret_cast<const char*>(data), size);
  uint64_t line = 0;
  while (!text.empty()) {
    const size_t nl = text.find('\n');
    const std::string_view l = text.substr(0, nl);
    ++line;
    auto r = parse_candump_line(l, "fuzz", line);
    if (r.ok()) {
      CandumpRecord rec = *r;
      rec.nanos = rec.nanos / 1000 * 1000;  // our writer keeps microseconds
      auto back = parse_candump_line(format_candump_line(rec), "fuzz", line);
      if (!back.ok() || !(*back == rec)) std::abort();
    } else if (r.error().line != line) {
      std::abort();
    }
    if (nl == std::string_view::npos) break;
    text.remove_prefix(nl + 1);
  }
  return 0;
}
