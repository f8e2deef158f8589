// The offline sources: a pump that decodes the next chunk of the file, and pacing by the
// samples' host (recording) time scaled by the playback factor.
#include <bisector/drivers/offline_sources.h>

#include <bisector/drivers/canhub/candump.h>
#include <bisector/drivers/canhub/codec.h>
#include <bisector/drivers/polhemus/codec.h>

#include <spdlog/spdlog.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <functional>
#include <thread>

namespace bisector::drivers {

namespace {

using namespace std::chrono;

class OfflineSource final : public Source {
 public:
  // `pump` appends the next chunk; returns false at the end of the file.
  OfflineSource(std::string desc, OfflineOptions o, std::function<bool(SampleBatch&)> pump)
      : desc_(std::move(desc)), opts_(o), pump_(std::move(pump)) {}

  std::string describe() const override {
    char f[32];
    std::snprintf(f, sizeof f, " x%.1f", opts_.factor);
    return desc_ + f;
  }
  bool is_live() const override { return false; }
  double nominal_rate() const override { return 240.0; }
  void stop() override { stopped_ = true; }
  SourceStats stats() const override { return stats_; }
  double now() const override {
    if (opts_.factor <= 0 || !started_) return last_time_;
    return play_time();
  }

  ReadStatus read(SampleBatch& out, milliseconds timeout) override {
    if (stopped_) return ReadStatus::end;
    while (!ended_ && pending_.samples.size() < 256 && pending_.events.size() < 256) {
      if (!pump_(pending_)) ended_ = true;
    }
    if (pending_.samples.empty() && pending_.events.empty()) return ReadStatus::end;
    if (!started_) {
      started_ = true;
      t0_host_ = pending_.samples.empty() ? 0.0 : pending_.samples.front().host_time;
      t0_steady_ = steady_seconds();
    }
    double limit = 1e300;
    if (opts_.factor > 0) {
      const double next =
          pending_.samples.empty() ? play_time() : pending_.samples.front().host_time;
      const double wait = (next - play_time()) / opts_.factor;
      if (wait > 0) {
        const double w = std::min(wait, duration<double>(timeout).count());
        std::this_thread::sleep_for(duration<double>(w));
        if (wait > w) {
          flush_events(out, play_time());
          return out.events.empty() ? ReadStatus::timeout : ReadStatus::data;
        }
      }
      limit = play_time();
    }
    size_t n = 0;
    while (n < pending_.samples.size() && pending_.samples[n].host_time <= limit) ++n;
    for (size_t i = 0; i < n; ++i) {
      last_time_ = pending_.samples[i].host_time;
      out.samples.push_back(pending_.samples[i]);
    }
    pending_.samples.erase(pending_.samples.begin(),
                           pending_.samples.begin() + static_cast<std::ptrdiff_t>(n));
    stats_.samples += n;
    flush_events(out, ended_ && pending_.samples.empty() ? 1e300 : last_time_);
    return ReadStatus::data;
  }

  SourceStats stats_;

 private:
  double play_time() const { return t0_host_ + (steady_seconds() - t0_steady_) * opts_.factor; }
  void flush_events(SampleBatch& out, double upto) {
    size_t k = 0;
    const bool at_end = ended_ && pending_.samples.empty();
    while (k < pending_.events.size() &&
           (std::isnan(pending_.events[k].time) ? at_end : pending_.events[k].time <= upto)) {
      auto& e = pending_.events[k];
      if (std::isnan(e.time)) e.time = last_time_;  // an end-of-file note
      if (e.kind == SourceEvent::Kind::resync) ++stats_.resyncs;
      if (e.kind == SourceEvent::Kind::dropped_frames) stats_.dropped_frames += e.count;
      out.events.push_back(e);
      ++k;
    }
    pending_.events.erase(pending_.events.begin(),
                          pending_.events.begin() + static_cast<std::ptrdiff_t>(k));
  }

  std::string desc_;
  OfflineOptions opts_;
  std::function<bool(SampleBatch&)> pump_;
  SampleBatch pending_;
  bool ended_ = false, started_ = false;
  std::atomic<bool> stopped_{false};
  double t0_host_ = 0, t0_steady_ = 0, last_time_ = 0;
};

}  // namespace

Result<std::unique_ptr<Source>> open_polhemus_raw(const std::string& path, OfflineOptions o) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f)
    return Error{std::string("cannot open Polhemus dump: ") + std::strerror(errno), path, {}, {}};
  auto file = std::shared_ptr<std::FILE>(f, [](std::FILE* p) { std::fclose(p); });
  auto codec = std::make_shared<polhemus::Codec>();
  auto pump = [file, codec, path](SampleBatch& out) {
    uint8_t buf[16384];
    const size_t n = std::fread(buf, 1, sizeof buf, file.get());
    if (n > 0) codec->feed({buf, n}, NAN, out);
    if (n < sizeof buf) {
      if (codec->state() != polhemus::Codec::State::syncing || codec->counters().samples == 0) {
        SourceEvent e;
        e.kind = SourceEvent::Kind::info;
        e.time = NAN;
        e.message = path + ": byte " + std::to_string(codec->counters().bytes) +
                    (codec->counters().samples == 0 ? ": no Polhemus records found"
                                                    : ": file ends inside a record");
        out.events.push_back(e);
      }
      return false;
    }
    return true;
  };
  return std::unique_ptr<Source>(new OfflineSource("polhemus-raw:" + path, o, pump));
}

Result<std::unique_ptr<Source>> open_candump(const std::string& path, OfflineOptions o) {
  auto r = canhub::CandumpReader::open(path);
  if (!r) return r.error();
  auto reader = std::shared_ptr<canhub::CandumpReader>(std::move(*r));
  std::shared_ptr<canhub::CandumpWriter> copy;
  if (!o.candump_path.empty()) {
    try {
      copy = std::make_shared<canhub::CandumpWriter>(o.candump_path);
    } catch (const BisectorError& e) {
      return e.error();
    }
  }
  auto codec = std::make_shared<canhub::HubCodec>();
  auto t0 = std::make_shared<double>(NAN);
  auto pump = [reader, copy, codec, t0](SampleBatch& out) {
    for (int i = 0; i < 512; ++i) {
      auto rec = reader->next();
      if (!rec || !*rec) {
        codec->flush(out);
        if (copy) copy->close();
        if (!rec) {
          spdlog::error("{}", rec.error().to_string());
          out.events.push_back(
              SourceEvent{SourceEvent::Kind::info, NAN, 0, rec.error().to_string()});
        }
        return false;
      }
      const auto& x = **rec;
      if (copy) copy->write(x);
      // Log time, re-based to the first line: the recording's host clock.
      const double abs = static_cast<double>(x.seconds) + x.nanos * 1e-9;
      if (std::isnan(*t0)) *t0 = abs;
      codec->feed(x.frame, abs - *t0, out);
    }
    return true;
  };
  return std::unique_ptr<Source>(new OfflineSource("candump:" + path, o, pump));
}

}  // namespace bisector::drivers
