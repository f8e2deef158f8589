// The replay source: a session played back through the Source interface on recording time.
#include <bisector/replay/replay_source.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <sstream>

namespace bisector::replay {
namespace {

using Clock = std::chrono::steady_clock;

// The session's frame period: from the header's rate, else from the data.
double frame_period(const Session& s, size_t i0, size_t i1) {
  if (s.metadata.sample_rate > 0.0) return 1.0 / s.metadata.sample_rate;
  size_t frames = 0;
  for (size_t i = i0; i < i1; ++i)
    if (i == i0 || s.samples[i].host_time != s.samples[i - 1].host_time) ++frames;
  if (frames >= 2) {
    const double span = s.samples[i1 - 1].host_time - s.samples[i0].host_time;
    if (span > 0.0) return span / double(frames - 1);
  }
  return 1.0 / 240.0;  // the trackers' usual rate; only matters for the loop shift
}

}  // namespace

Status validate(const ReplayOptions& o) {
  if (!std::isfinite(o.factor) || o.factor < 0.0)
    return Error{
        "replay factor must be a finite number >= 0 (got " + std::to_string(o.factor) + ")",
        {},
        {},
        {}};
  if (!std::isfinite(o.start) || !std::isfinite(o.end))
    return Error{"replay start and end must be finite", {}, {}, {}};
  if (o.start >= 0.0 && o.end >= 0.0 && o.end <= o.start)
    return Error{"replay end (" + std::to_string(o.end) + " s) must be after start (" +
                     std::to_string(o.start) + " s)",
                 {},
                 {},
                 {}};
  if (o.batch == 0) return Error{"replay batch must be at least 1", {}, {}, {}};
  return {};
}

struct ReplaySource::Impl {
  std::shared_ptr<const Session> session;
  std::string origin;
  ReplayOptions opts;
  size_t i0 = 0, i1 = 0;                     // sample range played
  std::vector<drivers::SourceEvent> events;  // in the range, by time
  double begin = 0.0, end = 0.0;             // host-time range [begin, end)
  double shift = 0.0;                        // host-time shift per loop pass
  uint64_t frame_shift = 0;                  // frame_no shift per loop pass

  mutable std::mutex mu;
  std::condition_variable cv;
  bool stopped = false;
  bool started = false;
  bool finished = false;
  size_t next = 0;
  size_t next_event = 0;
  uint64_t pass = 0;
  Clock::time_point wall0;
  double last_time = 0.0;  // host time of the last delivered sample (shifted)
  drivers::SourceStats stats;

  void setup() {
    const Status st = validate(opts);
    if (!st.ok()) throw BisectorError(Error{st.error().message, origin, {}, {}});
    opts.batch = std::max<size_t>(opts.batch, 1);
    const auto& v = session->samples;
    const double t0 = session_start(*session);
    const double lo = opts.start >= 0.0 ? t0 + opts.start : -INFINITY;
    const double hi = opts.end >= 0.0 ? t0 + opts.end : INFINITY;
    // Samples are in non-decreasing host_time order (the writer's contract); scan rather than
    // binary-search so that a file violating it still plays every sample of the range.
    i0 = 0;
    while (i0 < v.size() && !(v[i0].host_time >= lo)) ++i0;
    i1 = i0;
    while (i1 < v.size() && v[i1].host_time < hi) ++i1;
    if (i0 == i1) {
      begin = end = opts.start >= 0.0 ? lo : t0;
      shift = 0.0;
    } else {
      begin = opts.start >= 0.0 ? lo : v[i0].host_time;
      end = opts.end >= 0.0 ? hi : v[i1 - 1].host_time + frame_period(*session, i0, i1);
      shift = end - begin;
      uint64_t fmin = UINT64_MAX, fmax = 0;
      for (size_t i = i0; i < i1; ++i) {
        fmin = std::min(fmin, v[i].frame_no);
        fmax = std::max(fmax, v[i].frame_no);
      }
      frame_shift = fmax - fmin + 1;
    }
    for (const auto& e : session->events)
      if (e.time >= begin && e.time < end) events.push_back(e);
    std::stable_sort(events.begin(), events.end(),
                     [](const auto& a, const auto& b) { return a.time < b.time; });
    next = i0;
    last_time = begin;
  }

  double wall_to_recording(Clock::time_point t) const {
    return begin + std::chrono::duration<double>(t - wall0).count() * opts.factor;
  }

  void count_event(const drivers::SourceEvent& e) {
    using K = drivers::SourceEvent::Kind;
    if (e.kind == K::resync) ++stats.resyncs;
    if (e.kind == K::dropped_frames) stats.dropped_frames += e.count;
    if (e.kind == K::reconnected) ++stats.reconnects;
  }

  // Moves the events due by recording time `t` (shifted) into `out`.
  void deliver_events(double t, drivers::SampleBatch& out) {
    const double base = double(pass) * shift;
    while (next_event < events.size() && events[next_event].time + base <= t) {
      drivers::SourceEvent e = events[next_event++];
      e.time += base;
      count_event(e);
      out.events.push_back(std::move(e));
    }
  }

  drivers::ReadStatus read(drivers::SampleBatch& out, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mu);
    const auto now0 = Clock::now();
    if (!started) {
      started = true;
      wall0 = now0;
    }
    const auto deadline = now0 + std::clamp(timeout, std::chrono::milliseconds(0),
                                            std::chrono::milliseconds(86'400'000));
    size_t delivered = 0;
    size_t delivered_events = out.events.size();
    auto got_data = [&] { return delivered > 0 || out.events.size() > delivered_events; };
    while (true) {
      if (stopped) return got_data() ? drivers::ReadStatus::data : drivers::ReadStatus::end;
      if (finished) return got_data() ? drivers::ReadStatus::data : drivers::ReadStatus::end;
      if (next >= i1) {
        deliver_events(INFINITY, out);  // the pass's trailing events
        if (!opts.loop || i0 == i1) {
          finished = true;
          continue;
        }
        ++pass;
        next = i0;
        next_event = 0;
        continue;
      }
      const SensorSample& src = session->samples[next];
      const double t = src.host_time + double(pass) * shift;
      if (opts.factor > 0.0) {
        // Clamped so that odd times (NaN, 1e300 in a damaged or synthetic file) cannot
        // overflow the clock arithmetic: such a sample is simply due now or in 30 years.
        double wait_s = (t - begin) / opts.factor;
        wait_s = std::isnan(wait_s) ? 0.0 : std::clamp(wait_s, 0.0, 1e9);
        const auto due = wall0 + std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(wait_s));
        if (due > Clock::now()) {
          if (got_data()) return drivers::ReadStatus::data;
          if (due > deadline) {
            cv.wait_until(lock, deadline, [&] { return stopped; });
            if (stopped) return drivers::ReadStatus::end;
            return drivers::ReadStatus::timeout;
          }
          cv.wait_until(lock, due, [&] { return stopped; });
          continue;
        }
      }
      deliver_events(t, out);
      SensorSample s = src;
      s.host_time = t;
      s.device_time += double(pass) * shift;
      s.frame_no += pass * frame_shift;
      out.samples.push_back(s);
      last_time = t;
      ++stats.samples;
      ++next;
      if (++delivered >= opts.batch) return drivers::ReadStatus::data;
    }
  }

  double now() const {
    std::lock_guard lock(mu);
    if (opts.factor == 0.0 || !started) return last_time;
    double t = wall_to_recording(Clock::now());
    if (!opts.loop || finished) t = std::min(t, finished ? last_time : end);
    return std::max(t, last_time);
  }
};

ReplaySource::ReplaySource(const std::string& path, ReplayOptions opts)
    : impl_(std::make_unique<Impl>()) {
  auto rs = read_session(path);
  if (!rs.ok()) throw BisectorError(rs.error());
  if (rs->damage)
    spdlog::warn("{}: byte {}: {}; replaying the {} samples before it", path, rs->damage->offset,
                 rs->damage->reason, rs->session.samples.size());
  impl_->session = std::make_shared<const Session>(std::move(rs->session));
  impl_->origin = path;
  impl_->opts = opts;
  impl_->setup();
}

ReplaySource::ReplaySource(std::shared_ptr<const Session> session, ReplayOptions opts,
                           std::string origin)
    : impl_(std::make_unique<Impl>()) {
  if (!session) throw BisectorError("ReplaySource: no session");
  impl_->session = std::move(session);
  impl_->origin = std::move(origin);
  impl_->opts = opts;
  impl_->setup();
}

ReplaySource::~ReplaySource() = default;

std::string ReplaySource::describe() const {
  const ReplayOptions& o = impl_->opts;
  std::ostringstream s;
  s << "replay:" << impl_->origin << " x" << o.factor;
  if (o.start >= 0.0) s << " from " << o.start << " s";
  if (o.end >= 0.0) s << " to " << o.end << " s";
  if (o.loop) s << " loop";
  if (o.live) s << " as live";
  s << " (" << (impl_->i1 - impl_->i0) << " samples)";
  return s.str();
}

bool ReplaySource::is_live() const { return impl_->opts.live; }

std::optional<RigConfig> ReplaySource::rig() const { return impl_->session->rig; }

double ReplaySource::nominal_rate() const {
  const Session& s = *impl_->session;
  if (s.metadata.sample_rate > 0.0) return s.metadata.sample_rate;
  if (impl_->i1 - impl_->i0 < 2) return 0.0;
  return 1.0 / frame_period(s, impl_->i0, impl_->i1);
}

drivers::StreamInfo ReplaySource::stream_info() const {
  const Session& s = *impl_->session;
  drivers::StreamInfo info{s.metadata.subject, s.metadata.object, s.metadata.notes, s.metadata.extra, {}};
  info.labels.reserve(s.annotations.size());
  for (const Annotation& a : s.annotations) info.labels.push_back({a.label, a.start, a.end, a.object});
  return info;
}

drivers::ReadStatus ReplaySource::read(drivers::SampleBatch& out,
                                       std::chrono::milliseconds timeout) {
  return impl_->read(out, timeout);
}

void ReplaySource::stop() {
  {
    std::lock_guard lock(impl_->mu);
    impl_->stopped = true;
  }
  impl_->cv.notify_all();
}

double ReplaySource::now() const { return impl_->now(); }

drivers::SourceStats ReplaySource::stats() const {
  std::lock_guard lock(impl_->mu);
  return impl_->stats;
}

const Session& ReplaySource::session() const { return *impl_->session; }

Result<std::pair<std::string, ReplayOptions>> parse_replay_spec(const std::string& spec) {
  std::string rest = spec;
  if (rest.rfind("replay:", 0) == 0) rest = rest.substr(7);
  ReplayOptions o;
  std::string file = rest;
  const auto q = rest.rfind('?');
  auto bad = [&](const std::string& msg) { return Error{msg, spec, {}, {}}; };
  if (q != std::string::npos) {
    file = rest.substr(0, q);
    std::string query = rest.substr(q + 1);
    std::stringstream ss(query);
    std::string item;
    while (std::getline(ss, item, '&')) {
      if (item.empty()) continue;
      const auto eq = item.find('=');
      if (eq == std::string::npos)
        return bad("replay option '" + item + "' needs a value (key=value)");
      const std::string key = item.substr(0, eq), val = item.substr(eq + 1);
      double d = 0.0;
      const auto [p, ec] = std::from_chars(val.data(), val.data() + val.size(), d);
      const bool numeric = ec == std::errc() && p == val.data() + val.size() && !val.empty();
      if (key == "factor" || key == "start" || key == "end" || key == "batch") {
        if (!numeric) return bad("replay option " + key + "='" + val + "' is not a number");
        if (key == "factor") o.factor = d;
        if (key == "start") o.start = d;
        if (key == "end") o.end = d;
        if (key == "batch") {
          if (d < 1 || d > 1e7 || d != std::floor(d))
            return bad("replay option batch='" + val + "' must be a whole number >= 1");
          o.batch = size_t(d);
        }
      } else if (key == "loop" || key == "live") {
        bool flag = false;
        if (val == "1" || val == "true" || val == "yes")
          flag = true;
        else if (val == "0" || val == "false" || val == "no")
          flag = false;
        else
          return bad("replay option " + key + "='" + val + "' must be 1 or 0");
        (key == "loop" ? o.loop : o.live) = flag;
      } else {
        return bad("unknown replay option '" + key +
                   "' (known: factor, start, end, loop, batch, live)");
      }
    }
  }
  if (file.empty()) return bad("replay spec names no file (replay:FILE?factor=1)");
  const Status st = validate(o);
  if (!st.ok()) return bad(st.error().message);
  return std::pair{file, o};
}

Result<std::unique_ptr<ReplaySource>> open_replay(const std::string& spec) {
  auto parsed = parse_replay_spec(spec);
  if (!parsed.ok()) return parsed.error();
  auto& [file, opts] = parsed.value();
  auto rs = read_session(file);
  if (!rs.ok()) return rs.error();
  if (rs->damage)
    spdlog::warn("{}: byte {}: {}; replaying the {} samples before it", file, rs->damage->offset,
                 rs->damage->reason, rs->session.samples.size());
  try {
    return std::make_unique<ReplaySource>(std::make_shared<const Session>(std::move(rs->session)),
                                          opts, file);
  } catch (const BisectorError& e) {
    return e.error();
  }
}

}  // namespace bisector::replay
