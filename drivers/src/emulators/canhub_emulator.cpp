// The emulated CAN hub thread: one hub frame every 1/rate s, heartbeat once a second.
#include <bisector/drivers/emulators/canhub_emulator.h>

#include <bisector/drivers/can_transport.h>
#include <bisector/drivers/source.h>

#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace bisector::drivers::emulators {

using namespace bisector::drivers::canhub;

std::vector<CanFrame> hub_frames(uint16_t counter, uint32_t hub_time_us, int sensors, double rate,
                                 const Motion& motion, uint64_t frame) {
  std::vector<CanFrame> out;
  out.push_back(encode_sync({hub_time_us, counter, static_cast<uint8_t>(sensors),
                             static_cast<uint8_t>(std::lround(rate / 2))}));
  const uint8_t low = static_cast<uint8_t>(counter & 0xff);
  for (int s = 0; s < sensors; ++s) {
    const auto pose = motion(s + 1, frame);
    out.push_back(encode_position(s, pose ? pose->position : Eigen::Vector3d::Zero(), low,
                                  pose ? kHubOk : kHubOutOfRange));
    out.push_back(
        encode_orientation(s, pose ? pose->orientation : Eigen::Quaterniond::Identity(), low));
  }
  return out;
}

CanHubEmulatorOptions hub_options(const Playback& p) {
  return {.sensors = p.sensors, .rate = p.rate, .motion = p.motion};
}

uint64_t write_hub_log(CandumpWriter& log, const CanHubEmulatorOptions& opts, uint64_t frames,
                       double start, const std::string& iface) {
  const Motion motion = opts.motion ? opts.motion : default_motion();
  const auto per_second = static_cast<uint64_t>(std::max(1.0, std::round(opts.rate)));
  uint64_t lines = 0;
  for (uint64_t f = 0; f < frames; ++f) {
    std::vector<CanFrame> fr;
    if (f % per_second == 0) fr.push_back(encode_heartbeat(opts.node, kStateOperational));
    const auto hub = hub_frames(static_cast<uint16_t>(f),
                                static_cast<uint32_t>(static_cast<double>(f) * 1e6 / opts.rate),
                                opts.sensors, opts.rate, motion, f);
    fr.insert(fr.end(), hub.begin(), hub.end());
    const double t = start + static_cast<double>(f) / opts.rate;
    // 100 us apart, or closer if the frame period is too short for that.
    const double gap = std::min(1e-4, 1.0 / (opts.rate * static_cast<double>(fr.size() + 1)));
    for (size_t k = 0; k < fr.size(); ++k)
      log.write(fr[k], t + gap * static_cast<double>(k), iface);
    lines += fr.size();
  }
  return lines;
}

CanHubEmulator::CanHubEmulator(CanHubEmulatorOptions opts) : opts_(std::move(opts)) {
  if (!opts_.motion) opts_.motion = default_motion();
  thread_ = std::thread([this] { run(); });
}

CanHubEmulator::~CanHubEmulator() {
  stop_ = true;
  thread_.join();
  detach();
}

void CanHubEmulator::attach(int fd) {
  std::lock_guard lock(mu_);
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
}

void CanHubEmulator::detach() {
  std::lock_guard lock(mu_);
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void CanHubEmulator::drop_orientation(int sensor) {
  std::lock_guard lock(mu_);
  drop_rot_ = sensor;
}

void CanHubEmulator::skip_frames(uint16_t n) {
  std::lock_guard lock(mu_);
  skip_ = static_cast<uint16_t>(skip_ + n);
}

void CanHubEmulator::stall(double seconds) {
  std::lock_guard lock(mu_);
  stall_until_ = steady_seconds() + seconds;
}

void CanHubEmulator::run() {
  const double t0 = steady_seconds();
  uint64_t frame = 0;
  uint16_t counter = 0;
  double next_heartbeat = t0;
  while (!stop_) {
    const double due = t0 + static_cast<double>(frame) / opts_.rate;
    const double now = steady_seconds();
    if (now < due) {
      ::usleep(static_cast<useconds_t>(std::min(2000.0, (due - now) * 1e6)));
      continue;
    }
    std::lock_guard lock(mu_);
    counter = static_cast<uint16_t>(counter + skip_);
    skip_ = 0;
    std::vector<CanFrame> frames;
    if (now >= next_heartbeat) {
      frames.push_back(encode_heartbeat(opts_.node, kStateOperational));
      next_heartbeat = now + 1.0;
    }
    const auto hub = hub_frames(counter, static_cast<uint32_t>((due - t0) * 1e6), opts_.sensors,
                                opts_.rate, opts_.motion, frame);
    for (const auto& f : hub) {
      if (drop_rot_ >= 0 && f.id == kOrientationBase + static_cast<uint32_t>(drop_rot_)) {
        drop_rot_ = -1;
        continue;
      }
      frames.push_back(f);
    }
    if (fd_ >= 0 && now >= stall_until_) {
      for (const auto& f : frames) {
        unsigned char w[16];
        to_wire(f, w);
        if (::send(fd_, w, sizeof w, MSG_DONTWAIT | MSG_NOSIGNAL) != 16) break;  // bus full
      }
      ++sent_;
    }
    ++frame;
    counter = static_cast<uint16_t>(counter + 1);
  }
}

}  // namespace bisector::drivers::emulators
