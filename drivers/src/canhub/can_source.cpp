// The CAN hub device thread.
#include <bisector/drivers/canhub/can_source.h>

#include <bisector/drivers/canhub/candump.h>

#include "source_queue.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <thread>

namespace bisector::drivers::canhub {

using namespace std::chrono;
using Kind = SourceEvent::Kind;

namespace {
double unix_seconds() { return duration<double>(system_clock::now().time_since_epoch()).count(); }
}  // namespace

struct CanHubSource::Impl {
  CanTransportFactory factory;
  CanHubOptions opts;
  std::unique_ptr<CanTransport> first;
  std::unique_ptr<CandumpWriter> log;
  detail::SourceQueue queue;
  HubCodec codec;
  mutable std::mutex mu;
  SourceStats stats;
  double rate = 0.0;
  std::string desc;
  std::thread thread;

  Impl(CanTransportFactory f, CanHubOptions o)
      : factory(std::move(f)), opts(std::move(o)), codec(opts.codec) {}

  void event(Kind k, double t, std::string msg) {
    SampleBatch b;
    b.events.push_back(SourceEvent{k, t, 0, std::move(msg)});
    queue.push(std::move(b));
  }

  void run() {
    std::unique_ptr<CanTransport> t = std::move(first);
    milliseconds backoff = opts.backoff_initial;
    bool streamed = false;
    double gap_start = 0.0;
    std::string last_err;
    std::vector<CanFrame> frames;
    SampleBatch batch;
    while (!queue.stopped()) {
      if (!t) {
        auto r = factory();
        if (!r) {
          if (r.error().to_string() != last_err) {
            last_err = r.error().to_string();
            spdlog::warn("{}: {}", opts.name, last_err);
          }
          queue.sleep_for(backoff);
          backoff = std::min(backoff * 2, opts.backoff_max);
          continue;
        }
        t = std::move(*r);
        last_err.clear();
      }
      {
        std::lock_guard lock(mu);
        desc = t->describe();
      }
      // Connected once the first SYNC arrives: a bus with no hub on it is not a connection.
      bool announced = false;
      double last_sync = steady_seconds();
      uint64_t syncs = codec.counters().syncs;
      std::string why;
      codec.reset_stream();
      while (!queue.stopped()) {
        frames.clear();
        auto r = t->read(frames, milliseconds(50));
        const double now = steady_seconds();
        if (!r) {
          why = "device lost: " + r.error().to_string();
          break;
        }
        const double wall = log ? unix_seconds() : 0.0;
        for (const auto& f : frames) {
          if (log) log->write(f, wall, opts.iface);
          codec.feed(f, now, batch);
        }
        if (codec.counters().syncs != syncs) {
          syncs = codec.counters().syncs;
          last_sync = now;
          if (!announced) {
            announced = true;
            backoff = opts.backoff_initial;
            SourceEvent e{streamed ? Kind::reconnected : Kind::connected, now, 0,
                          "CAN hub on " + t->describe()};
            if (streamed) {
              char gap[64];
              std::snprintf(gap, sizeof gap, " after a gap of %.3f s", now - gap_start);
              e.message += gap;
              std::lock_guard lock(mu);
              ++stats.reconnects;
            }
            batch.events.insert(batch.events.begin(), std::move(e));
            streamed = true;
          }
        } else if (now - last_sync > duration<double>(opts.watchdog).count()) {
          char msg[96];
          std::snprintf(msg, sizeof msg, "watchdog: no SYNC for %.1f s", now - last_sync);
          why = msg;
          break;
        }
        {
          std::lock_guard lock(mu);
          const auto& c = codec.counters();
          stats.samples = c.samples + c.missing;
          stats.dropped_frames = c.dropped_frames;
          stats.resyncs = c.mismatched + c.malformed;
          rate = codec.rate();
        }
        queue.push(std::move(batch));
      }
      codec.flush(batch);
      queue.push(std::move(batch));
      if (log) log->flush();
      if (queue.stopped()) break;
      spdlog::warn("{}: {}", opts.name, why);
      if (announced || !streamed) {
        gap_start = last_sync;
        if (announced) event(Kind::disconnected, last_sync, why);
      }
      t.reset();
      queue.sleep_for(backoff);
      backoff = std::min(backoff * 2, opts.backoff_max);
    }
    if (log) log->close();
  }
};

CanHubSource::CanHubSource(CanTransportFactory factory, std::unique_ptr<CanTransport> first,
                           CanHubOptions opts)
    : impl_(std::make_unique<Impl>(std::move(factory), std::move(opts))) {
  if (!impl_->opts.candump_path.empty())
    impl_->log = std::make_unique<CandumpWriter>(impl_->opts.candump_path);
  impl_->first = std::move(first);
  if (impl_->first) impl_->desc = impl_->first->describe();
  impl_->thread = std::thread([this] { impl_->run(); });
}

CanHubSource::~CanHubSource() {
  stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

std::string CanHubSource::describe() const {
  std::lock_guard lock(impl_->mu);
  return impl_->opts.name + " (" + impl_->desc + ")";
}

double CanHubSource::nominal_rate() const {
  std::lock_guard lock(impl_->mu);
  return impl_->rate > 0 ? impl_->rate : 240.0;
}

ReadStatus CanHubSource::read(SampleBatch& out, std::chrono::milliseconds timeout) {
  return impl_->queue.pop(out, timeout);
}

void CanHubSource::stop() {
  impl_->queue.stop();
  impl_->queue.wake_sleepers();
}

SourceStats CanHubSource::stats() const {
  std::lock_guard lock(impl_->mu);
  return impl_->stats;
}

}  // namespace bisector::drivers::canhub
