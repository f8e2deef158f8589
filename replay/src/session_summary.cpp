// summarize(): the counts and quality figures `bisector info` prints for a session.
#include <bisector/replay/session.h>

#include <algorithm>

namespace bisector::replay {

SessionSummary summarize(const Session& s) {
  SessionSummary out;
  out.samples = s.samples.size();
  out.nominal_rate = s.metadata.sample_rate;
  std::map<uint16_t, SessionSummary::Sensor> by_id;
  for (uint16_t id : s.rig.sensor_ids()) by_id[id].id = id;
  const size_t rig_sensors = by_id.size();
  uint64_t prev_frame = 0;
  for (size_t i = 0; i < s.samples.size(); ++i) {
    const SensorSample& x = s.samples[i];
    SessionSummary::Sensor& sn = by_id[x.sensor_id];
    sn.id = x.sensor_id;
    ++sn.samples;
    const auto st = size_t(x.status);
    if (st < sn.status.size()) ++sn.status[st];
    if (i == 0 || x.frame_no != prev_frame) {
      if (i > 0 && x.frame_no > prev_frame + 1) out.frame_gaps += x.frame_no - prev_frame - 1;
      ++out.frames;
      prev_frame = x.frame_no;
    }
  }
  if (!s.samples.empty()) {
    out.first_time = s.samples.front().host_time;
    out.last_time = s.samples.back().host_time;
    out.duration = out.last_time - out.first_time;
    out.first_frame = s.samples.front().frame_no;
    out.last_frame = s.samples.back().frame_no;
    if (out.frames >= 2 && out.duration > 0.0)
      out.measured_rate = double(out.frames - 1) / out.duration;
    const uint64_t expected = out.frames * rig_sensors;
    // Only samples of rig sensors can fill a frame's expected slots.
    uint64_t rig_samples = 0;
    for (uint16_t id : s.rig.sensor_ids()) rig_samples += by_id[id].samples;
    out.missing_samples = expected > rig_samples ? expected - rig_samples : 0;
  }
  for (auto& [id, sn] : by_id) {
    if (auto b = s.rig.bone_for_sensor(id))
      sn.on = std::string(bone_name(*b));
    else if (s.rig.object_sensor(id) != nullptr)
      sn.on = "object " + s.rig.object->name;
    else
      sn.on = "not in rig";
    out.sensors.push_back(sn);
  }
  for (const auto& e : s.events) {
    ++out.events[std::string(drivers::event_kind_name(e.kind))];
    if (e.kind == drivers::SourceEvent::Kind::dropped_frames) out.dropped_frames += e.count;
  }
  return out;
}

}  // namespace bisector::replay
