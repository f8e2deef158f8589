// Sessions as emulator playback (see session_playback.h).
#include <bisector/replay/session_playback.h>

namespace bisector::replay {

Result<drivers::emulators::Playback> playback_from_session(const Session& session,
                                                           const std::string& where) {
  const double rate = session.metadata.sample_rate > 0 ? session.metadata.sample_rate : 240.0;
  return drivers::emulators::playback_from_samples(session.samples, rate, where);
}

Result<drivers::emulators::Playback> playback_from_session_file(const std::string& path) {
  auto rs = read_session(path);
  if (!rs.ok()) return rs.error();
  return playback_from_session(rs->session, path);
}

}  // namespace bisector::replay
