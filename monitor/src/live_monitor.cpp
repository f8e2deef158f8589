// The live monitor sink: poses, IBS, ticks and events to the page.
#include <bisector/monitor/live_monitor.h>

#include <bisector/monitor/frames.h>
#include <bisector/monitor/setup.h>
#include <bisector/pipeline/feature.h>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

namespace bisector::monitor {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

json latency_json(const live::LatencySummary& l) {
  return {{"count", l.count}, {"p50_ms", l.p50_ms}, {"p99_ms", l.p99_ms}, {"max_ms", l.max_ms}};
}

json counters_json(const live::LiveCounters& c) {
  return {{"samples", c.samples},
          {"frames", c.frames},
          {"invalid_frames", c.invalid_frames},
          {"rejected_poses", c.rejected_poses},
          {"held_poses", c.held_poses},
          {"decimated", c.decimated},
          {"dropped", c.dropped},
          {"features", c.features},
          {"invalid_features", c.invalid_features},
          {"keyframes", c.keyframes},
          {"events", c.events},
          {"resyncs", c.resyncs},
          {"device_dropped_frames", c.device_dropped_frames},
          {"stream_seconds", c.stream_seconds},
          {"wall_seconds", c.wall_seconds},
          {"feature_latency", latency_json(c.feature_latency)},
          {"event_latency", latency_json(c.event_latency)}};
}

}  // namespace

struct LiveMonitor::Impl {
  RigConfig rig;
  LiveMonitorOptions opts;
  json hello;
  std::optional<Outgoing> mesh;
  std::unique_ptr<Server> server;

  // Poses (ingest thread): each part's PartStatus, 4 bits each.
  Clock::time_point last_pose{};
  std::atomic<uint64_t> part_states{0};
  std::atomic<uint64_t> frames_seen{0};

  // The IBS thread: the newest frame, taken at the pose rate.
  std::mutex mu;
  std::condition_variable cv;
  std::optional<RigFrame> latest;
  bool stopping = false;
  std::atomic<int> level{1};
  std::thread ibs_thread;

  live::LiveCounters last_counters;
  uint64_t last_frames = 0;
  std::optional<Clock::time_point> last_tick;

  void ibs_loop() {
    std::optional<pipeline::FeatureEngine> engine;
    uint64_t done_frame = ~uint64_t{0};
    const auto period = std::chrono::duration<double>(1.0 / opts.ibs_rate);
    while (true) {
      std::optional<RigFrame> f;
      {
        std::unique_lock lock(mu);
        cv.wait_for(lock, period, [&] { return stopping; });
        if (stopping) return;
        if (latest && latest->frame_no != done_frame) f = latest;
      }
      if (!f || server->clients() == 0) continue;
      try {
        if (!engine) engine.emplace(rig, opts.cfg);
        const pipeline::FrameIbs a = engine->analyse(*f);
        done_frame = f->frame_no;
        if (!a.feature.valid) continue;
        server->publish(binary_message(encode(ibs_frame(a, engine->body(), level.load(), opts.ibs_bytes))));
      } catch (const std::exception& e) {
        spdlog::warn("monitor: no IBS for the page: {}", e.what());
        return;
      }
    }
  }
};

LiveMonitor::LiveMonitor(ServerOptions so, const RigConfig& rig, LiveMonitorOptions opts) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.rig = rig;
  m.opts = std::move(opts);
  m.level = std::clamp(m.opts.ibs_level, 0, 4);
  m.hello = {{"type", "hello"}, {"schema", kSchemaVersion}, {"mode", "live"}, {"source", m.opts.source}, {"rig", rig_json(rig)}};
  if (rig.object) {
    auto mesh = pipeline::load_mesh(resolve_mesh(rig), rig.object->mesh_scale);
    if (mesh) m.mesh = binary_message(encode(mesh_frame(*mesh)));
    else spdlog::warn("monitor: the page gets no object mesh: {}", mesh.error().to_string());
  }
  so.on_connect = [&m] {
    json h = m.hello;
    h["level"] = m.level.load();
    std::vector<Outgoing> out{text_message(h.dump())};
    if (m.mesh) out.push_back(*m.mesh);
    return out;
  };
  so.on_message = [&m](const ClientMessage& msg) -> std::vector<Outgoing> {
    if (const auto* s = std::get_if<SetLevel>(&msg)) m.level = s->level;
    if (const auto* p = std::get_if<Ping>(&msg)) return {text_message(json{{"type", "pong"}, {"id", p->id}}.dump())};
    return {};
  };
  m.server = std::make_unique<Server>(std::move(so));
  if (m.opts.ibs_rate > 0) m.ibs_thread = std::thread([&m] { m.ibs_loop(); });
}

LiveMonitor::~LiveMonitor() {
  {
    std::lock_guard lock(impl_->mu);
    impl_->stopping = true;
  }
  impl_->cv.notify_all();
  if (impl_->ibs_thread.joinable()) impl_->ibs_thread.join();
  impl_->server->stop();
}

Server& LiveMonitor::server() { return *impl_->server; }

void LiveMonitor::on_frame(const RigFrame& f) {
  Impl& m = *impl_;
  uint64_t states = 0;
  for (int b = 0; b <= kBoneCount; ++b) {
    const bool valid = b < kBoneCount ? f.bone_valid[b] : f.object_valid;
    states |= static_cast<uint64_t>(part_status(valid, f.part_status[b])) << (4 * b);
  }
  m.part_states = states;
  ++m.frames_seen;
  const auto now = Clock::now();
  if (std::chrono::duration<double>(now - m.last_pose).count() < 1.0 / m.opts.pose_rate) return;
  m.last_pose = now;
  m.server->publish(binary_message(encode(poses_frame(f))));
  if (m.opts.ibs_rate > 0) {
    std::lock_guard lock(m.mu);
    m.latest = f;
  }
}

void LiveMonitor::on_event(const recognizer::InteractionEvent& e) {
  impl_->server->publish(text_message(json{{"type", "event"},
                                           {"label", e.label},
                                           {"object", e.object},
                                           {"start", e.start_time},
                                           {"end", e.end_time},
                                           {"emitted_at", e.emitted_at},
                                           {"distance", e.distance},
                                           {"score", e.score}}
                                          .dump()));
}

void LiveMonitor::on_provisional(const recognizer::ProvisionalLabel& p) {
  Impl& m = *impl_;
  m.server->publish(text_message(json{{"type", "provisional"}, {"t", p.time}, {"label", p.label}, {"score", p.score}}.dump()));
}

void LiveMonitor::on_tick(const live::Tick& t) {
  Impl& m = *impl_;
  // Each class's best alignment ending now; no alignment yet: null score and distance.
  auto finite = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
  json classes = json::array();
  for (const auto& c : t.classes)
    classes.push_back({{"label", c.label},
                       {"score", finite(c.score)},
                       {"distance", finite(c.distance())},
                       {"threshold", c.threshold},
                       {"clip", c.clip}});
  json parts = json::array();
  const uint64_t states = m.part_states;
  for (int b = 0; b <= kBoneCount; ++b) parts.push_back(part_status_name(static_cast<PartStatus>((states >> (4 * b)) & 0xf)));
  // Rates over the last tick, from the counters' differences.
  const auto& c = t.counters;
  const auto now = Clock::now();
  const double dt = m.last_tick ? std::chrono::duration<double>(now - *m.last_tick).count() : 0.0;
  json rates = nullptr;
  if (dt > 0)
    rates = {{"samples_hz", static_cast<double>(c.samples - m.last_counters.samples) / dt},
             {"frames_hz", static_cast<double>(m.frames_seen.load() - m.last_frames) / dt},
             {"features_hz", static_cast<double>(c.features - m.last_counters.features) / dt}};
  m.last_counters = c;
  m.last_frames = m.frames_seen.load();
  m.last_tick = now;
  const ServerStats ss = m.server->stats();
  json candidate = nullptr;
  if (t.candidate) candidate = {{"label", t.candidate->label}, {"score", t.candidate->score}};
  m.server->publish(text_message(json{{"type", "tick"},
                                      {"t", t.stream_time},
                                      {"candidate", candidate},
                                      {"classes", classes},
                                      {"parts", parts},
                                      {"counters", counters_json(c)},
                                      {"rates", rates},
                                      {"server", {{"clients", ss.clients}, {"dropped", ss.dropped}, {"sent", ss.sent}}}}
                                     .dump()));
}

void LiveMonitor::close(const live::LiveCounters& c) {
  impl_->server->publish(text_message(json{{"type", "end"}, {"counters", counters_json(c)}}.dump()));
}

std::unique_ptr<LiveMonitor> start_live_monitor(const std::string& spec, const std::string& token_file,
                                                const std::string& source, const std::string& rig_path,
                                                const PipelineConfig& cfg, const std::string& mode) {
  bool generated = false;
  ServerOptions so = server_options(spec, token_file, &generated);
  LiveMonitorOptions mo;
  mo.cfg = cfg;
  mo.source = source;
  auto mon = std::make_unique<LiveMonitor>(std::move(so), rig_for_source(source, rig_path), mo);
  announce(mon->server(), generated, mode);
  return mon;
}

}  // namespace bisector::monitor
