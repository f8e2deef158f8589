// The CAN hub frame state machine (see codec.h).
#include <bisector/drivers/canhub/codec.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace bisector::drivers::canhub {

namespace {

int16_t get_i16(const CanFrame& f, int at) {
  return static_cast<int16_t>(static_cast<uint16_t>(f.data[at] | (f.data[at + 1] << 8)));
}

SensorStatus status_from(uint8_t b) {
  switch (b) {
    case kHubOk:
      return SensorStatus::ok;
    case kHubMissing:
      return SensorStatus::missing;
    case kHubOutOfRange:
      return SensorStatus::out_of_range;
    case kHubDistorted:
      return SensorStatus::distorted;
    default:
      return SensorStatus::invalid;
  }
}

std::string state_name(uint8_t s) {
  switch (s) {
    case kStateBoot:
      return "boot";
    case kStateOperational:
      return "operational";
    case kStatePreOperational:
      return "pre-operational";
    default:
      return "state " + std::to_string(s);
  }
}

}  // namespace

HubCodec::HubCodec(HubCodecOptions opts) : opts_(opts), clock_(opts.clock_window) {
  node_state_.fill(-1);
}

void HubCodec::reset_stream() {
  in_frame_ = false;
  last_counter_.reset();
  last_hub_time_.reset();
  hub_time_hi_ = 0;
  clock_.reset();
  halves_ = {};
}

void HubCodec::event(SampleBatch& out, SourceEvent::Kind k, uint64_t count, std::string msg) {
  SourceEvent e;
  e.kind = k;
  e.time = event_time_;
  e.count = count;
  e.message = std::move(msg);
  out.events.push_back(std::move(e));
}

void HubCodec::try_emit(int s, SampleBatch& out) {
  Half& h = halves_[s];
  if (!h.have_pos || !h.have_rot || h.emitted) return;
  h.emitted = true;
  SensorSample x;
  x.sensor_id = static_cast<uint16_t>(s + opts_.sensor_id_base);
  x.frame_no = frame_no_;
  x.device_time = device_time_;
  x.host_time = host_time_;
  x.position = h.position;
  x.orientation = h.q;
  x.status = h.q_valid ? status_from(h.status) : SensorStatus::invalid;
  if (x.status != SensorStatus::ok) x.quality = x.status == SensorStatus::distorted ? 0.5f : 0.0f;
  ++counters_.samples;
  out.samples.push_back(x);
}

void HubCodec::finish_frame(SampleBatch& out) {
  if (!in_frame_) return;
  for (int s = 0; s < sensor_count_; ++s) {
    if (halves_[s].emitted) continue;
    SensorSample x;
    x.sensor_id = static_cast<uint16_t>(s + opts_.sensor_id_base);
    x.status = SensorStatus::missing;
    x.quality = 0.0f;
    x.frame_no = frame_no_;
    x.device_time = device_time_;
    x.host_time = host_time_;
    ++counters_.missing;
    out.samples.push_back(x);
  }
  in_frame_ = false;
}

void HubCodec::flush(SampleBatch& out) { finish_frame(out); }

void HubCodec::feed(const CanFrame& f, double host_time, SampleBatch& out) {
  ++counters_.frames;
  event_time_ = std::isfinite(host_time) ? host_time : host_time_;
  if (f.error) {
    ++counters_.error_frames;
    // Bus errors come in bursts: one event per second is enough to see them in a session.
    if (event_time_ - last_error_event_ >= 1.0) {
      last_error_event_ = event_time_;
      char buf[96];
      std::snprintf(buf, sizeof buf,
                    "CAN error frame (class 0x%03x, data[1] 0x%02x, data[2] 0x%02x)", f.id,
                    f.data[1], f.data[2]);
      event(out, SourceEvent::Kind::info, counters_.error_frames, buf);
    }
    return;
  }
  if (f.extended) {
    ++counters_.ignored;
    return;
  }
  const uint32_t id = f.id;
  if (id == kSyncId) {
    if (f.dlc < 8 || f.rtr) {
      ++counters_.malformed;
      return;
    }
    finish_frame(out);
    const SyncPayload s = decode_sync(f);
    if (last_hub_time_ && s.hub_time_us < *last_hub_time_ &&
        (*last_hub_time_ - s.hub_time_us) > 0x80000000u)
      hub_time_hi_ += 0x100000000ull;
    last_hub_time_ = s.hub_time_us;
    if (!last_counter_) {
      frame_no_ = s.frame_counter;
    } else {
      const uint16_t gap = static_cast<uint16_t>(s.frame_counter - *last_counter_ - 1);
      if (gap < 0x8000) {
        if (gap > 0) {
          counters_.dropped_frames += gap;
          event(out, SourceEvent::Kind::dropped_frames, gap,
                "hub frame counter jumped from " + std::to_string(*last_counter_) + " to " +
                    std::to_string(s.frame_counter));
        }
        frame_no_ += uint64_t(gap) + 1;
      } else {
        // Counter went back: the hub restarted. Keep frame_no increasing, refit the clock.
        event(out, SourceEvent::Kind::info, 0,
              "hub frame counter went back from " + std::to_string(*last_counter_) + " to " +
                  std::to_string(s.frame_counter) + " (hub restarted?)");
        frame_no_ += 1;
        clock_.reset();
        hub_time_hi_ = 0;
      }
    }
    last_counter_ = s.frame_counter;
    ++counters_.syncs;
    device_time_ = static_cast<double>(hub_time_hi_ + s.hub_time_us) * 1e-6;
    host_time_ = std::isfinite(host_time) ? clock_.update(device_time_, host_time) : device_time_;
    sensor_count_ = s.sensor_count > kMaxSensors ? kMaxSensors : s.sensor_count;
    rate_ = 2.0 * s.rate_half_hz;
    counter_low_ = static_cast<uint8_t>(s.frame_counter & 0xff);
    halves_ = {};
    in_frame_ = true;
    return;
  }
  const bool pos = id >= kPositionBase && id < kPositionBase + kMaxSensors;
  const bool rot = id >= kOrientationBase && id < kOrientationBase + kMaxSensors;
  if (pos || rot) {
    const int s = static_cast<int>(id - (pos ? kPositionBase : kOrientationBase));
    if (f.dlc < 8 || f.rtr) {
      ++counters_.malformed;
      return;
    }
    // A half from another frame is never paired with this one: it is dropped here and the
    // sample is reported missing when the frame ends.
    if (!in_frame_ || f.data[6] != counter_low_) {
      ++counters_.mismatched;
      return;
    }
    if (s >= sensor_count_) {
      ++counters_.malformed;
      return;
    }
    Half& h = halves_[s];
    if (pos) {
      h.position =
          Eigen::Vector3d(get_i16(f, 0), get_i16(f, 2), get_i16(f, 4)) * kMetresPerPositionUnit;
      h.status = f.data[7];
      h.have_pos = true;
    } else {
      const double x = get_i16(f, 0) / kQuaternionScale, y = get_i16(f, 2) / kQuaternionScale,
                   z = get_i16(f, 4) / kQuaternionScale;
      const double w2 = 1.0 - (x * x + y * y + z * z);
      // Rounding to 1/32767 may push w^2 a little below zero; more than that is corrupt.
      h.q_valid = w2 > -2e-4;
      double w = std::sqrt(std::max(0.0, w2));
      if (f.data[7] & 1) w = -w;
      h.q =
          h.q_valid ? Eigen::Quaterniond(w, x, y, z).normalized() : Eigen::Quaterniond::Identity();
      h.have_rot = true;
    }
    try_emit(s, out);
    return;
  }
  if (id >= kHeartbeatBase && id < kHeartbeatBase + 128) {
    if (f.dlc < 1 || f.rtr) {
      ++counters_.malformed;
      return;
    }
    const int node = static_cast<int>(id - kHeartbeatBase);
    const uint8_t st = f.data[0];
    if (node_state_[node] != st) {
      const int prev = node_state_[node];
      node_state_[node] = st;
      if (prev == kStateOperational && st == kStateBoot)
        event(out, SourceEvent::Kind::reset, 0, "hub node " + std::to_string(node) + " rebooted");
      else
        event(out, SourceEvent::Kind::info, 0,
              "hub node " + std::to_string(node) + ": " + state_name(st));
    }
    return;
  }
  ++counters_.ignored;
}

}  // namespace bisector::drivers::canhub
