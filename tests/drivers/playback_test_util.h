// A recorded session for the emulator playback tests (written with the session writer, read
// back through replay/session_playback.h), and the check that what a driver decoded through
// a real transport is every frame of it, each sample matching within the wire's precision.
#pragma once

#include <bisector/drivers/source.h>
#include <bisector/replay/session.h>
#include <bisector/replay/session_playback.h>

#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include "test_tmp.h"

namespace bisector::drivers::test {

inline constexpr int kPlaybackFrames = 300;  ///< 1.25 s at 240 Hz
inline constexpr int kPlaybackSensors = 16;

/// The recorded sample of `sensor` in the session's `index`-th frame. Frames are numbered
/// from 7000 (the emulators renumber them); positions span a few metres, orientations all
/// around (qw of both signs); sensor 15 drops out every 7th frame, sensor 14 is out of range
/// for a stretch.
inline SensorSample playback_truth(int index, int sensor) {
  SensorSample s;
  const double t = index / 240.0, k = sensor;
  s.sensor_id = static_cast<uint16_t>(sensor);
  s.frame_no = 7000 + static_cast<uint64_t>(index);
  s.host_time = 50.0 + t;
  s.device_time = t;
  s.position = {1.2 * std::sin(0.9 * t + k), -0.7 + 0.6 * std::cos(1.3 * t + 0.5 * k),
                1.0 + 0.3 * std::sin(2.1 * t + k)};
  s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(
      3.0 * t + 0.4 * k, Eigen::Vector3d(std::sin(k), std::cos(k), 0.5).normalized()));
  if (sensor == 15 && index % 7 == 3) s.status = SensorStatus::missing;
  if (sensor == 14 && index >= 100 && index < 120) s.status = SensorStatus::out_of_range;
  return s;
}

/// Writes the session (240 Hz) under the test tmp directory and returns its path.
inline std::string write_playback_session(const std::string& name) {
  std::filesystem::create_directories(BISECTOR_TEST_TMP);
  const std::string path = std::string(BISECTOR_TEST_TMP) + "/" + name + ".bsn";
  replay::SessionWriter w(path, replay::SessionMetadata{"s", "box", "playback", 240.0, {}},
                          default_rig());
  for (int f = 0; f < kPlaybackFrames; ++f)
    for (int s = 0; s < kPlaybackSensors; ++s) w.write(playback_truth(f, s));
  w.close();
  return path;
}

/// The session of write_playback_session, read back as emulator playback.
inline drivers::emulators::Playback load_playback(const std::string& name) {
  auto p = replay::playback_from_session_file(write_playback_session(name));
  if (!p.ok()) FAIL(p.error().to_string());
  REQUIRE(p->frames == uint64_t(kPlaybackFrames));
  REQUIRE(p->station_mask == 0xffffu);
  REQUIRE(p->sensors == kPlaybackSensors);
  REQUIRE(p->rate == 240.0);
  return std::move(*p);
}

/// True once every sensor has more than a whole pass of the session.
inline bool has_full_pass(const SampleBatch& b) {
  std::map<uint16_t, size_t> n;
  for (const auto& s : b.samples) ++n[s.sensor_id];
  if (n.size() < size_t(kPlaybackSensors)) return false;
  for (const auto& [id, c] : n)
    if (c < size_t(kPlaybackFrames) + 10) return false;
  return true;
}

/// Every sensor's frames are consecutive (none lost or repeated) and cover the session; each
/// sample is the session's sample for device frame mod the session length: position within
/// `pos_tol` m per axis, orientation within `ang_tol` rad, not-ok samples out of range.
inline void check_playback(const SampleBatch& got, double pos_tol, double ang_tol) {
  REQUIRE(has_full_pass(got));
  std::map<uint16_t, std::set<uint64_t>> frames;
  size_t bad_pos = 0, bad_rot = 0, bad_status = 0;
  double worst_pos = 0, worst_rot = 0;
  for (const auto& s : got.samples) {
    REQUIRE(s.sensor_id < kPlaybackSensors);
    REQUIRE(frames[s.sensor_id].insert(s.frame_no).second);  // never twice
    const SensorSample truth =
        playback_truth(int(s.frame_no % uint64_t(kPlaybackFrames)), s.sensor_id);
    if (truth.status != SensorStatus::ok) {
      bad_status += s.status != SensorStatus::out_of_range;
      continue;
    }
    bad_status += s.status != SensorStatus::ok;
    const double dp = (s.position - truth.position).cwiseAbs().maxCoeff();
    const double dr = s.orientation.angularDistance(truth.orientation);
    worst_pos = std::max(worst_pos, dp);
    worst_rot = std::max(worst_rot, dr);
    bad_pos += !(dp <= pos_tol);
    bad_rot += !(dr <= ang_tol);
  }
  INFO("worst position error " << worst_pos << " m, orientation " << worst_rot << " rad");
  CHECK(bad_status == 0);
  CHECK(bad_pos == 0);
  CHECK(bad_rot == 0);
  for (const auto& [id, fs] : frames) {
    INFO("sensor " << id);
    CHECK(*fs.rbegin() - *fs.begin() + 1 == fs.size());  // consecutive: nothing lost
    CHECK(fs.size() > size_t(kPlaybackFrames));
  }
  for (const auto& e : got.events) CHECK(e.kind != SourceEvent::Kind::dropped_frames);
}

}  // namespace bisector::drivers::test
