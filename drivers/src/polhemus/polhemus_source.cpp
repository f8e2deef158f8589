// The Polhemus device thread: start-up, streaming, watchdog, reconnect and reset escalation.
#include <bisector/drivers/polhemus/polhemus_source.h>

#include <bisector/drivers/polhemus/commands.h>

#include "source_queue.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <thread>

namespace bisector::drivers::polhemus {

using namespace std::chrono;
using Kind = SourceEvent::Kind;

struct PolhemusSource::Impl {
  ByteTransportFactory factory;
  PolhemusOptions opts;
  std::unique_ptr<ByteTransport> first;
  detail::SourceQueue queue;
  Codec codec;
  mutable std::mutex mu;  // guards the fields below
  SourceStats stats;
  std::vector<int> stations;
  std::string transport_desc;
  std::thread thread;
  bool transport_failed = false;  // the last start-up failed in the transport, not the protocol

  Impl(ByteTransportFactory f, PolhemusOptions o)
      : factory(std::move(f)), opts(std::move(o)), codec(opts.codec) {}

  void event(Kind k, double t, uint64_t count, std::string msg) {
    SampleBatch b;
    b.events.push_back(SourceEvent{k, t, count, std::move(msg)});
    if (k == Kind::reconnected) {
      std::lock_guard lock(mu);
      ++stats.reconnects;
    }
    queue.push(std::move(b));
  }

  Status send(ByteTransport& t, std::string_view text) {
    Status s = t.write(encode_command(text));
    if (!s) transport_failed = true;
    return s;
  }

  // Reads and discards until the line is quiet for drain_quiet (or `max` passed).
  Status drain(ByteTransport& t, milliseconds max) {
    const auto end = steady_clock::now() + max;
    auto quiet_since = steady_clock::now();
    std::vector<uint8_t> buf;
    while (steady_clock::now() < end && !queue.stopped()) {
      buf.clear();
      auto r = t.read(buf, milliseconds(20));
      if (!r) {
        transport_failed = true;
        return r.error();
      }
      if (*r > 0)
        quiet_since = steady_clock::now();
      else if (steady_clock::now() - quiet_since >= opts.drain_quiet)
        break;
    }
    return {};
  }

  Result<StationMasks> startup(ByteTransport& t, int level) {
    transport_failed = false;
    const double t0 = steady_seconds();
    if (Status s = send(t, kStopContinuous); !s) return s.error();
    const auto reset = reset_commands(level);
    if (!reset.empty()) {
      std::string list;
      for (const auto& c : reset) list += (list.empty() ? "" : ", ") + c;
      event(Kind::reset, t0, static_cast<uint64_t>(level),
            "reset level " + std::to_string(level) + ": " + list);
    }
    for (const auto& c : reset) {
      if (Status s = send(t, c); !s) return s.error();
      if (c == kReinitialise) {
        // The unit reboots: wait it out, discarding whatever it says meanwhile.
        const auto until = steady_clock::now() + opts.reinit_wait;
        std::vector<uint8_t> buf;
        while (steady_clock::now() < until && !queue.stopped()) {
          buf.clear();
          if (auto r = t.read(buf, milliseconds(20)); !r) {
            transport_failed = true;
            return r.error();
          }
        }
      }
    }
    if (Status s = drain(t, opts.drain_max); !s) return s.error();
    for (const auto& c : configuration_commands(opts.hemisphere))
      if (Status s = send(t, c); !s) return s.error();
    if (Status s = send(t, kActiveStations); !s) return s.error();
    // The answer to ^U0 proves the unit listens and speaks binary.
    Codec probe(opts.codec);
    std::vector<Reply> replies;
    SampleBatch ignored;
    std::vector<uint8_t> buf;
    std::optional<StationMasks> masks;
    const auto end = steady_clock::now() + opts.reply_timeout;
    while (!masks && steady_clock::now() < end && !queue.stopped()) {
      buf.clear();
      auto r = t.read(buf, milliseconds(20));
      if (!r) {
        transport_failed = true;
        return r.error();
      }
      probe.feed(buf, steady_seconds(), ignored, &replies);
      for (const auto& rep : replies) {
        if (rep.header.error != 0)
          event(Kind::info, steady_seconds(), rep.header.error,
                "device error " + std::to_string(rep.header.error) + " for command " +
                    std::to_string(rep.header.command));
        if (auto m = parse_station_reply(rep)) masks = m;
      }
      replies.clear();
    }
    if (!masks)
      return Error{"no answer to ^U0 within " + std::to_string(opts.reply_timeout.count()) +
                       " ms (unit off, wrong port, or not in a state to talk)",
                   t.describe(),
                   {},
                   {}};
    if (masks->active == 0)
      return Error{"the unit reports no active stations (are the sensors plugged in?)",
                   t.describe(),
                   {},
                   {}};
    if (Status s = send(t, kClearTimestamp); !s) return s.error();
    codec.reset_stream();
    if (Status s = send(t, kContinuous); !s) return s.error();
    {
      std::lock_guard lock(mu);
      stations = stations_in(masks->active);
    }
    return *masks;
  }

  // Streams until the device is lost or silent; returns why, and the last data time.
  std::string stream(ByteTransport& t, double& last_data) {
    std::vector<uint8_t> buf;
    SampleBatch batch;
    last_data = steady_seconds();
    while (!queue.stopped()) {
      buf.clear();
      auto r = t.read(buf, milliseconds(50));
      const double now = steady_seconds();
      if (!r) return "device lost: " + r.error().to_string();
      if (*r > 0) {
        last_data = now;
        codec.feed(buf, now, batch);
        const auto& c = codec.counters();
        {
          std::lock_guard lock(mu);
          stats.samples = c.samples;
          stats.resyncs = c.resyncs;
          stats.dropped_frames = c.dropped_frames;
        }
        queue.push(std::move(batch));
      } else if (now - last_data > duration<double>(opts.watchdog).count()) {
        char msg[96];
        std::snprintf(msg, sizeof msg, "watchdog: no data for %.1f s", now - last_data);
        return msg;
      }
    }
    return {};
  }

  void run() {
    std::unique_ptr<ByteTransport> t = std::move(first);
    int level = 0;
    milliseconds backoff = opts.backoff_initial;
    bool streamed = false;
    double gap_start = 0.0;
    std::string last_open_error;
    auto back_off = [&] {
      queue.sleep_for(backoff);
      backoff = std::min(backoff * 2, opts.backoff_max);
    };
    while (!queue.stopped()) {
      if (!t) {
        auto r = factory();
        if (!r) {
          const std::string msg = r.error().to_string();
          if (msg != last_open_error) {
            spdlog::warn("{}: {}", opts.name, msg);
            event(Kind::info, steady_seconds(), 0, "cannot open device: " + msg);
            last_open_error = msg;
          }
          back_off();
          continue;
        }
        t = std::move(*r);
        last_open_error.clear();
        std::lock_guard lock(mu);
        transport_desc = t->describe();
      }
      auto st = startup(*t, level);
      if (queue.stopped()) break;
      if (!st) {
        spdlog::warn("{}: start-up failed: {}", opts.name, st.error().to_string());
        event(Kind::info, steady_seconds(), static_cast<uint64_t>(level),
              "start-up failed: " + st.error().to_string());
        if (transport_failed)
          t.reset();  // reopen
        else
          level = std::min(level + 1, opts.max_reset_level);  // escalate the reset
        back_off();
        continue;
      }
      level = 0;
      backoff = opts.backoff_initial;
      const double now = steady_seconds();
      const auto fam = codec.family().value_or(Family::liberty);
      std::string what = std::string(family_name(fam)) + " via " + t->describe() + ", " +
                         std::to_string(stations_in(st->active).size()) + " active stations";
      if (streamed) {
        char gap[64];
        std::snprintf(gap, sizeof gap, " after a gap of %.3f s", now - gap_start);
        event(Kind::reconnected, now, 0, what + gap);
      } else {
        event(Kind::connected, now, 0, what);
      }
      streamed = true;
      double last_data = now;
      const std::string why = stream(*t, last_data);
      if (queue.stopped()) {
        (void)t->write(encode_command(kStopContinuous));
        break;
      }
      spdlog::warn("{}: {}", opts.name, why);
      gap_start = last_data;
      event(Kind::disconnected, last_data, 0, why);
      t.reset();  // close; reopen and reset (a watchdog starts at reset level 1)
      if (why.rfind("watchdog", 0) == 0) level = 1;
      back_off();
    }
  }
};

PolhemusSource::PolhemusSource(ByteTransportFactory factory, PolhemusOptions opts)
    : PolhemusSource(std::move(factory), nullptr, std::move(opts)) {}

PolhemusSource::PolhemusSource(ByteTransportFactory factory, std::unique_ptr<ByteTransport> first,
                               PolhemusOptions opts)
    : impl_(std::make_unique<Impl>(std::move(factory), std::move(opts))) {
  impl_->first = std::move(first);
  if (impl_->first) impl_->transport_desc = impl_->first->describe();
  impl_->thread = std::thread([this] { impl_->run(); });
}

PolhemusSource::~PolhemusSource() {
  stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

std::string PolhemusSource::describe() const {
  std::lock_guard lock(impl_->mu);
  return impl_->opts.name +
         (impl_->transport_desc.empty() ? "" : " (" + impl_->transport_desc + ")");
}

ReadStatus PolhemusSource::read(SampleBatch& out, std::chrono::milliseconds timeout) {
  return impl_->queue.pop(out, timeout);
}

void PolhemusSource::stop() {
  impl_->queue.stop();
  impl_->queue.wake_sleepers();
}

SourceStats PolhemusSource::stats() const {
  std::lock_guard lock(impl_->mu);
  return impl_->stats;
}

std::vector<int> PolhemusSource::stations() const {
  std::lock_guard lock(impl_->mu);
  return impl_->stations;
}

}  // namespace bisector::drivers::polhemus
