// The Polhemus record state machine (see codec.h). Bytes are parsed in place from buf_;
// a mismatch at any state advances pos_ by one byte, so garbage costs one pass per byte.
#include <bisector/drivers/polhemus/codec.h>

#include <cmath>
#include <string>

namespace bisector::drivers::polhemus {

namespace {

// Extends a 32-bit device counter: a drop by more than half the range is a wrap.
uint64_t extend32(uint32_t raw, std::optional<uint32_t>& last_raw, uint64_t& hi) {
  if (last_raw && raw < *last_raw && (*last_raw - raw) > 0x80000000u) hi += 0x100000000ull;
  last_raw = raw;
  return hi + raw;
}

bool plausible(const DataRecord& r) {
  double qn = 0;
  for (float q : r.quaternion) {
    if (!std::isfinite(q)) return false;
    qn += double(q) * q;
  }
  for (float p : r.position)
    if (!std::isfinite(p) || std::abs(p) > 1e4f) return false;
  // A Polhemus always sends unit quaternions; far from unit means we framed garbage.
  return std::abs(std::sqrt(qn) - 1.0) < 0.05;
}

}  // namespace

Codec::Codec(CodecOptions opts) : opts_(opts), clock_(opts.clock_window) { buf_.reserve(4096); }

void Codec::reset_stream() {
  buf_.clear();
  pos_ = 0;
  state_ = State::syncing;
  skip_run_ = 0;
  last_frame_raw_.reset();
  frame_hi_ = 0;
  last_ts_raw_.reset();
  ts_hi_ = 0;
  last_frame_.reset();
  clock_.reset();
}

void Codec::skip_one() {
  if (skip_run_ == 0) skip_start_ = stream_offset_ + pos_;
  ++skip_run_;
  ++pos_;
  state_ = State::syncing;
}

void Codec::feed(std::span<const uint8_t> bytes, double host_time, SampleBatch& out,
                 std::vector<Reply>* replies) {
  counters_.bytes += bytes.size();
  buf_.insert(buf_.end(), bytes.begin(), bytes.end());
  for (;;) {
    const size_t avail = buf_.size() - pos_;
    const uint8_t* p = buf_.data() + pos_;
    if (state_ == State::syncing) {
      if (avail < 2) break;
      const auto fam = family_from_magic(p[0], p[1]);
      if (!fam || (opts_.family && *fam != *opts_.family)) {
        skip_one();
        continue;
      }
      state_ = State::awaiting_station;
    }
    if (state_ == State::awaiting_station) {
      if (avail < 3) break;
      if (p[2] > opts_.max_stations) {
        skip_one();
        continue;
      }
      state_ = State::header;
    }
    if (state_ == State::header) {
      if (avail < kHeaderSize) break;
      const uint16_t size = static_cast<uint16_t>(p[6] | (p[7] << 8));
      const bool data = p[3] == kCmdContinuous || p[3] == kCmdSingle;
      // Data belongs to a station; the reserved byte is always zero.
      if (size > kMaxPayload || (data && p[2] == 0) || p[5] != 0) {
        skip_one();
        continue;
      }
      state_ = State::partial;
    }
    // PARTIAL: wait for the whole payload the header announced.
    const uint16_t size = static_cast<uint16_t>(p[6] | (p[7] << 8));
    if (avail < kHeaderSize + size) break;
    RecordHeader h{*family_from_magic(p[0], p[1]), p[2], p[3], p[4], size};
    if (!dispatch(h, p + kHeaderSize, host_time, out, replies)) {
      skip_one();
      continue;
    }
    if (skip_run_ > 0) {
      ++counters_.resyncs;
      counters_.bytes_skipped += skip_run_;
      SourceEvent e;
      e.kind = SourceEvent::Kind::resync;
      e.time = std::isfinite(host_time) ? host_time : frame_host_;
      e.count = skip_run_;
      e.message = "skipped " + std::to_string(skip_run_) + " bytes of garbage at byte " +
                  std::to_string(skip_start_);
      out.events.push_back(std::move(e));
      skip_run_ = 0;
    }
    pos_ += kHeaderSize + size;
    state_ = State::syncing;
  }
  // Compact: keep only the unparsed tail.
  if (pos_ > 0) {
    stream_offset_ += pos_;
    buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(pos_));
    pos_ = 0;
  }
}

bool Codec::dispatch(const RecordHeader& h, const uint8_t* payload, double host_time,
                     SampleBatch& out, std::vector<Reply>* replies) {
  const bool data = h.command == kCmdContinuous || h.command == kCmdSingle;
  if (!data) {
    ++counters_.records;
    seen_family_ = h.family;
    if (replies)
      replies->push_back(Reply{h, std::vector<uint8_t>(payload, payload + h.payload_size)});
    return true;
  }
  if (h.payload_size != kDataPayloadSize) {
    // Well framed but not our output list: keep sync, say so once.
    ++counters_.records;
    ++counters_.unexpected_records;
    if (!warned_unexpected_) {
      warned_unexpected_ = true;
      SourceEvent e;
      e.kind = SourceEvent::Kind::info;
      e.time = std::isfinite(host_time) ? host_time : frame_host_;
      e.message = "data record with a " + std::to_string(h.payload_size) +
                  "-byte payload (expected " + std::to_string(kDataPayloadSize) +
                  "): the output list is not O*,8,9,11,3,7";
      out.events.push_back(std::move(e));
    }
    return true;
  }
  const DataRecord r = decode_data_payload({payload, kDataPayloadSize});
  if (!plausible(r)) return false;
  ++counters_.records;
  seen_family_ = h.family;

  const std::optional<uint32_t> prev_ts = last_ts_raw_;
  const uint64_t ts = extend32(r.timestamp_ms, last_ts_raw_, ts_hi_);
  const double device_time = static_cast<double>(ts) * 1e-3;
  const uint64_t frame = extend32(r.frame_count, last_frame_raw_, frame_hi_);
  if (!last_frame_ || frame != *last_frame_) {
    if (last_frame_ && frame > *last_frame_ + 1) {
      const uint64_t lost = frame - *last_frame_ - 1;
      counters_.dropped_frames += lost;
      SourceEvent e;
      e.kind = SourceEvent::Kind::dropped_frames;
      e.time = frame_host_;
      e.count = lost;
      e.message = "device frame counter jumped from " + std::to_string(*last_frame_) + " to " +
                  std::to_string(frame);
      out.events.push_back(std::move(e));
    } else if (last_frame_ && frame < *last_frame_) {
      SourceEvent e;
      e.kind = SourceEvent::Kind::info;
      e.time = frame_host_;
      e.message = "device frame counter went back from " + std::to_string(*last_frame_) + " to " +
                  std::to_string(frame) + " (device restarted?)";
      out.events.push_back(std::move(e));
    }
    // The device clock restarted (Q0 or a reboot): the old fit no longer applies.
    if (prev_ts && r.timestamp_ms + 1000u < *prev_ts && (*prev_ts - r.timestamp_ms) < 0x80000000u)
      clock_.reset();
    last_frame_ = frame;
    frame_host_ = std::isfinite(host_time) ? clock_.update(device_time, host_time) : device_time;
  }

  SensorSample s;
  s.sensor_id = static_cast<uint16_t>(h.station - 1 + opts_.sensor_id_base);
  s.frame_no = frame;
  s.device_time = device_time;
  s.host_time = frame_host_;
  s.position = Eigen::Vector3d(r.position[0], r.position[1], r.position[2]) * opts_.metres_per_unit;
  s.orientation =
      Eigen::Quaterniond(r.quaternion[0], r.quaternion[1], r.quaternion[2], r.quaternion[3])
          .normalized();
  if (r.distortion < 0) {
    s.status = SensorStatus::out_of_range;
    s.quality = 0.0f;
  } else if ((r.distortion & 0xff) != 0) {
    s.status = SensorStatus::distorted;
    s.quality = 1.0f - static_cast<float>(r.distortion & 0xff) / 255.0f;
  }
  ++counters_.samples;
  out.samples.push_back(s);
  return true;
}

}  // namespace bisector::drivers::polhemus
