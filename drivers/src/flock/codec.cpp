// The Flock of Birds POS_QUAT state machine (see codec.h).
#include <bisector/drivers/flock/codec.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace bisector::drivers::flock {

int16_t record_word(std::span<const uint8_t> rec, int i) {
  const auto lo = static_cast<unsigned>(rec[static_cast<size_t>(2 * i)] & 0x7f);
  const auto hi = static_cast<unsigned>(rec[static_cast<size_t>(2 * i + 1)] & 0x7f);
  return static_cast<int16_t>(static_cast<uint16_t>(((hi << 7) | lo) << 2));
}

void append_pos_quat(std::vector<uint8_t>& out, const Pose& pose, double range_inches,
                     int address) {
  auto word = [](double v) {
    // 14 significant bits: the two lowest of the 16-bit word are not sent, so round to the
    // nearest multiple of 4 (in units of 1/32768).
    return static_cast<int>(std::clamp(std::round(v * 8192.0), -8192.0, 8191.0));
  };
  int words[7];
  for (int i = 0; i < 3; ++i) words[i] = word(pose.position[i] / kMetresPerInch / range_inches);
  const auto& q = pose.orientation;
  words[3] = word(q.w());
  words[4] = word(q.x());
  words[5] = word(q.y());
  words[6] = word(q.z());
  for (int i = 0; i < 7; ++i) {
    const uint8_t lo = static_cast<uint8_t>(words[i] & 0x7f);
    out.push_back(i == 0 ? static_cast<uint8_t>(lo | 0x80) : lo);
    out.push_back(static_cast<uint8_t>((words[i] >> 7) & 0x7f));
  }
  if (address > 0) out.push_back(static_cast<uint8_t>(address & 0x7f));
}

FlockCodec::FlockCodec(FlockCodecOptions opts) : opts_(opts) {}

void FlockCodec::reset_stream() {
  state_ = State::syncing;
  have_ = 0;
  last_address_ = 1 << 30;
}

void FlockCodec::end_skip(double host_time, SampleBatch& out) {
  if (skip_run_ == 0) return;
  SourceEvent e;
  e.kind = SourceEvent::Kind::resync;
  e.time = std::isfinite(host_time) ? host_time : static_cast<double>(frame_) / opts_.nominal_rate;
  e.count = skip_run_;
  e.message = "Flock of Birds stream: skipped " + std::to_string(skip_run_) + " bytes from byte " +
              std::to_string(skip_start_);
  out.events.push_back(std::move(e));
  ++counters_.resyncs;
  skip_run_ = 0;
}

void FlockCodec::feed(std::span<const uint8_t> bytes, double host_time, SampleBatch& out) {
  const size_t want = kRecordSize + (opts_.group_mode ? 1 : 0);
  for (const uint8_t b : bytes) {
    const uint64_t offset = counters_.bytes++;
    if (b & 0x80) {
      // A phasing bit always starts a record: whatever was collected was a broken one.
      if (state_ == State::record) {
        if (skip_run_ == 0) skip_start_ = offset - have_;
        skip_run_ += have_;
        counters_.bytes_skipped += have_;
      }
      end_skip(host_time, out);
      state_ = State::record;
      rec_[0] = b;
      have_ = 1;
      continue;
    }
    if (state_ == State::syncing) {
      if (skip_run_ == 0) skip_start_ = offset;
      ++skip_run_;
      ++counters_.bytes_skipped;
      continue;
    }
    rec_[have_++] = b;
    if (have_ == want) {
      record(host_time, out);
      state_ = State::syncing;
      have_ = 0;
    }
  }
}

void FlockCodec::record(double host_time, SampleBatch& out) {
  ++counters_.records;
  const std::span<const uint8_t> r(rec_.data(), kRecordSize);
  int address = 1;
  if (opts_.group_mode) {
    address = rec_[kRecordSize];
    if (address < 1 || address > kMaxAddress) {
      ++counters_.bad_address;
      return;
    }
    if (address <= last_address_) ++frame_;
    last_address_ = address;
  } else {
    ++frame_;
  }
  SensorSample s;
  s.sensor_id = static_cast<uint16_t>(address - 1 + opts_.sensor_id_base);
  s.frame_no = frame_ - 1;
  s.device_time = static_cast<double>(s.frame_no) / opts_.nominal_rate;
  s.host_time = std::isfinite(host_time) ? host_time : s.device_time;
  const double to_m = opts_.range_inches / 32768.0 * kMetresPerInch;
  s.position = Eigen::Vector3d(record_word(r, 0), record_word(r, 1), record_word(r, 2)) * to_m;
  const Eigen::Quaterniond q(record_word(r, 3) / 32768.0, record_word(r, 4) / 32768.0,
                             record_word(r, 5) / 32768.0, record_word(r, 6) / 32768.0);
  if (std::abs(q.norm() - 1.0) <= 0.05) {
    s.orientation = q.normalized();
    ++counters_.samples;
  } else {
    s.status = SensorStatus::invalid;  // framing is sound (phasing bits): the data is not
    s.quality = 0.0f;
  }
  out.samples.push_back(s);
}

}  // namespace bisector::drivers::flock
