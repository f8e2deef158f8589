// Shared pieces of the Source interface.
#include <bisector/drivers/source.h>

namespace bisector::drivers {

std::string_view event_kind_name(SourceEvent::Kind k) {
  switch (k) {
    case SourceEvent::Kind::connected: return "connected";
    case SourceEvent::Kind::disconnected: return "disconnected";
    case SourceEvent::Kind::reconnected: return "reconnected";
    case SourceEvent::Kind::resync: return "resync";
    case SourceEvent::Kind::dropped_frames: return "dropped_frames";
    case SourceEvent::Kind::reset: return "reset";
    case SourceEvent::Kind::info: return "info";
  }
  return "unknown";
}

double steady_seconds() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

}  // namespace bisector::drivers
