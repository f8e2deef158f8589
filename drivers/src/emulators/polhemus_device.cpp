// The emulated Polhemus device (see polhemus_device.h). Its frame counter runs from power-on
// at the configured rate whether or not it streams, as the real unit's does, so a stall
// shows up on the host as a frame-counter jump.
#include <bisector/drivers/emulators/polhemus_device.h>

#include <bisector/drivers/polhemus/commands.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>

namespace bisector::drivers::emulators {

using namespace bisector::drivers::polhemus;

Motion default_motion() {
  return [](int station, uint64_t frame) -> std::optional<Pose> {
    const double t = static_cast<double>(frame) / 240.0;
    const double a = 0.5 * t + 0.4 * station;
    Pose p;
    p.position =
        Eigen::Vector3d(0.3 * std::cos(a) + 0.05 * station, 0.3 * std::sin(a), 0.1 * station);
    p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()) *
                                       Eigen::AngleAxisd(0.2 * station, Eigen::Vector3d::UnitX()));
    return p;
  };
}

Result<Playback> playback_from_samples(const std::vector<SensorSample>& samples, double rate,
                                       const std::string& where) {
  if (samples.empty()) return Error{"no samples to stream", where, {}, {}};
  if (!(rate > 0.0)) return Error{"no frame rate to stream at", where, {}, {}};
  // One row per recorded frame, one column per station.
  std::map<uint64_t, size_t> row_of;
  for (const auto& s : samples) row_of.emplace(s.frame_no, 0);
  size_t n = 0;
  for (auto& [frame, row] : row_of) row = n++;
  using Row = std::array<std::optional<Pose>, kMaxStations>;
  auto rows = std::make_shared<std::vector<Row>>(n);
  Playback p;
  p.rate = rate;
  p.frames = n;
  for (const auto& s : samples) {
    const std::string sensor = "sensor " + std::to_string(s.sensor_id);
    if (s.sensor_id >= kMaxStations)
      return Error{sensor + ": an emulated device streams sensors 0..15 only", where, {}, {}};
    p.station_mask |= 1u << s.sensor_id;
    p.sensors = std::max(p.sensors, s.sensor_id + 1);
    if (s.status != SensorStatus::ok) continue;
    if (!s.position.allFinite() || !s.orientation.coeffs().allFinite())
      return Error{
          sensor + ", frame " + std::to_string(s.frame_no) + ": pose is not finite", where, {}, {}};
    (*rows)[row_of[s.frame_no]][s.sensor_id] = Pose{s.position, s.orientation};
  }
  p.motion = [rows](int station, uint64_t frame) -> std::optional<Pose> {
    if (station < 1 || station > kMaxStations) return std::nullopt;
    return (*rows)[frame % rows->size()][static_cast<size_t>(station - 1)];
  };
  return p;
}

EmulatedPolhemusOptions polhemus_options(const Playback& p) {
  return {.stations = p.station_mask, .rate = p.rate, .motion = p.motion};
}

EmulatedPolhemus::EmulatedPolhemus(EmulatedPolhemusOptions opts) : opts_(std::move(opts)) {
  if (!opts_.motion) opts_.motion = default_motion();
  defaults();
}

void EmulatedPolhemus::defaults() {
  binary_ = false;
  cm_ = false;
  streaming_ = false;
  list_ok_ = false;
  line_.clear();
}

uint64_t EmulatedPolhemus::frame_at(double t) const {
  return static_cast<uint64_t>(std::max(0.0, (t - power_t0_) * opts_.rate)) + frame_skip_;
}

void EmulatedPolhemus::receive(std::span<const uint8_t> bytes, double t) {
  std::lock_guard lock(mu_);
  if (power_t0_ < 0) power_t0_ = t;
  for (uint8_t b : bytes) {
    if (b == '\r' || b == '\n') {
      if (!line_.empty()) command(line_, t);
      line_.clear();
    } else if (line_.size() < 256) {
      line_.push_back(static_cast<char>(b));
    }
  }
}

void EmulatedPolhemus::command(const std::string& wire, double t) {
  const std::string text = command_text(wire);
  log_.push_back(text);
  if (t < busy_until_) return;  // still booting: the command is lost
  if (wedged_ > 0) {
    const bool unwedge = (wedged_ == 1 && text == "F0") || (wedged_ <= 2 && text == "^Y");
    if (!unwedge) return;
    wedged_ = 0;
  }
  if (text == "P") {
    if (streaming_) {
      streaming_ = false;
    } else {
      emit_frame(frame_at(t), t, kCmdSingle);
    }
  } else if (text == "C") {
    streaming_ = true;
    next_frame_ = frame_at(t) + 1;  // the first frame measured after the command
  } else if (text == "F0" || text == "F1") {
    binary_ = text == "F1";
  } else if (text == "U0" || text == "U1") {
    cm_ = text == "U1";
  } else if (text.rfind("O*,", 0) == 0) {
    list_ok_ = text == std::string(kOutputList);
  } else if (text == "Q0") {
    clock_t0_ = t;
  } else if (text == "^U0") {
    if (binary_) {
      append_station_reply(out_, opts_.family, opts_.stations, opts_.stations);
    } else {
      char buf[64];
      std::snprintf(buf, sizeof buf, "00u%08x\r\n", opts_.stations);
      out_.insert(out_.end(), buf, buf + std::strlen(buf));
    }
  } else if (text == "^Y") {
    defaults();
    busy_until_ = t + opts_.boot_seconds;
    frame_skip_ = 0;
    power_t0_ = t + opts_.boot_seconds;
  } else if (text.rfind("H*,", 0) == 0) {
    // hemisphere: accepted, no effect on the emulated field
  } else if (binary_) {
    // Unknown command: an error record, as the unit answers in binary mode.
    append_record(
        out_, RecordHeader{opts_.family, 0, static_cast<uint8_t>(text.empty() ? 0 : text[0]), 1, 0},
        {});
  }
}

void EmulatedPolhemus::emit_frame(uint64_t frame, double t, uint8_t cmd) {
  const double frame_t = power_t0_ + static_cast<double>(frame - frame_skip_) / opts_.rate;
  for (int s = 1; s <= kMaxStations; ++s) {
    if (!(opts_.stations & (1u << (s - 1)))) continue;
    if (garbage_ > 0) {
      for (; garbage_ > 0; --garbage_) {
        rng_ = rng_ * 1103515245u + 12345u;
        out_.push_back(static_cast<uint8_t>(rng_ >> 16));
      }
    }
    const std::optional<Pose> pose = opts_.motion(s, frame);
    const double unit = cm_ ? 100.0 : 100.0 / 2.54;
    if (!binary_) {
      char buf[160];
      const Pose p = pose.value_or(Pose{});
      const int n =
          std::snprintf(buf, sizeof buf, "%2d %8.3f %8.3f %8.3f\r\n", s, p.position.x() * unit,
                        p.position.y() * unit, p.position.z() * unit);
      out_.insert(out_.end(), buf, buf + n);
      continue;
    }
    DataRecord r;
    r.timestamp_ms = static_cast<uint32_t>(std::max(0.0, (frame_t - clock_t0_) * 1000.0));
    r.frame_count = static_cast<uint32_t>(frame);
    if (pose) {
      for (int i = 0; i < 3; ++i) r.position[i] = static_cast<float>(pose->position[i] * unit);
      const auto& q = pose->orientation;
      r.quaternion = {float(q.w()), float(q.x()), float(q.y()), float(q.z())};
    } else {
      r.distortion = kDistortionOutOfRange;
    }
    if (list_ok_) {
      append_data_record(out_, opts_.family, static_cast<uint8_t>(s), r, cmd);
    } else {
      // Another output list: position only (12 bytes), which the host should notice.
      std::vector<uint8_t> tmp;
      append_data_record(tmp, opts_.family, static_cast<uint8_t>(s), r, cmd);
      std::vector<uint8_t> payload(tmp.begin() + kHeaderSize + 12, tmp.begin() + kHeaderSize + 24);
      append_record(out_, RecordHeader{opts_.family, static_cast<uint8_t>(s), cmd, 0, 12}, payload);
    }
  }
  ++frames_sent_;
}

std::vector<uint8_t> EmulatedPolhemus::poll(double t) {
  std::lock_guard lock(mu_);
  if (power_t0_ < 0) power_t0_ = t;
  if (streaming_ && t >= busy_until_) {
    const uint64_t cur = frame_at(t);
    if (cur >= next_frame_ + 240) next_frame_ = cur - 239;  // never flood after a long pause
    for (uint64_t f = next_frame_; f <= cur && cur > 0; ++f) {
      const double ft = power_t0_ + static_cast<double>(f - frame_skip_) / opts_.rate;
      if (ft >= stall_from_ && ft < stall_until_) continue;
      emit_frame(f, t, kCmdContinuous);
    }
    next_frame_ = cur + 1;
  }
  std::vector<uint8_t> o;
  o.swap(out_);
  if (t >= stall_from_ && t < stall_until_) o.clear();  // silent: replies are lost too
  return o;
}

void EmulatedPolhemus::inject_garbage(size_t n) {
  std::lock_guard lock(mu_);
  garbage_ += n;
}

void EmulatedPolhemus::stall(double t_from, double seconds) {
  std::lock_guard lock(mu_);
  stall_from_ = t_from;
  stall_until_ = t_from + seconds;
}

void EmulatedPolhemus::skip_frames(uint32_t n) {
  std::lock_guard lock(mu_);
  frame_skip_ += n;
  next_frame_ += n;
}

void EmulatedPolhemus::wedge(int level) {
  std::lock_guard lock(mu_);
  wedged_ = level;
}

void EmulatedPolhemus::power_cycle() {
  std::lock_guard lock(mu_);
  defaults();
}

std::vector<std::string> EmulatedPolhemus::commands() const {
  std::lock_guard lock(mu_);
  return log_;
}

bool EmulatedPolhemus::streaming() const {
  std::lock_guard lock(mu_);
  return streaming_;
}

uint64_t EmulatedPolhemus::frames_sent() const {
  std::lock_guard lock(mu_);
  return frames_sent_;
}

}  // namespace bisector::drivers::emulators
