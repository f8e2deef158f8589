// A recorded session as what the emulated devices stream (drivers/emulators): the Polhemus
// behind a pty or umockdev, and the CAN hub, play its frames at its rate, for tests and for
// people without a rig.
#pragma once

#include <bisector/drivers/emulators/polhemus_device.h>
#include <bisector/replay/session.h>
#include <bisector/result.h>

#include <string>

namespace bisector::replay {

/// The frames of `session` (see emulators::playback_from_samples), at its sample rate (240 Hz
/// if it records none). `where` names it in errors.
Result<drivers::emulators::Playback> playback_from_session(const Session& session,
                                                           const std::string& where);
/// Reads the session file at `path` (a damaged tail is left out, as replay does) and plays it.
Result<drivers::emulators::Playback> playback_from_session_file(const std::string& path);

}  // namespace bisector::replay
