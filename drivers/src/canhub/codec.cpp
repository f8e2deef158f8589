// The CAN hub frame state machine (see codec.h).
#include <bisector/drivers/canhub/codec.h>

#include <cmath>
#include <string>

namespace bisector::drivers::canhub {

namespace {

int16_t get_i16(const CanFrame& f, int at) {
  return static_cast<int16_t>(static_cast<uint16_t>(f.data[at] | (f.data[at + 1] << 8)));
}

SensorStatus status_from(uint8_t b) {
  switch (b) {
    case kHubOk: return SensorStatus::ok;
    case kHubMissing: return SensorStatus::missing;
    case kHubOutOfRange: return SensorStatus::out_of_range;
    case kHubDistorted: return SensorStatus::distorted;
    default: return SensorStatus::invalid;
  }
}

std::string state_name(uint8_t s) {
  switch (s) {
    case kStateBoot: return "boot";
    case kStateOperational: return "operational";
    case kStatePreOperational: return "pre-operational";
    default: return "state " + std::to_string(s);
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
  e.time = host_time_;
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
  if (f.error) {
    ++counters_.errors_seen_guard;
  }
}

}  // namespace bisector::drivers::canhub
