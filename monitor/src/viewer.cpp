// Viewer and review back ends (viewer.h).
#include <bisector/monitor/viewer.h>

#include <bisector/monitor/frames.h>
#include <bisector/monitor/protocol.h>
#include <bisector/pipeline/feature.h>
#include <bisector/pipeline/frame_assembly.h>
#include <bisector/recognizer/database.h>
#include <bisector/live/run.h>
#include <bisector/replay/session.h>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

namespace bisector::monitor {
namespace {

using nlohmann::json;

ApiResponse reply(const json& j, int status = 200) { return {status, j.dump(), "application/json"}; }
ApiResponse error_reply(int status, const std::string& why) { return reply(json{{"error", why}}, status); }

/// A request's query parameter, or empty.
std::string query_param(const std::string& target, const std::string& key) {
  const auto q = target.find('?');
  if (q == std::string::npos) return {};
  std::string_view s = std::string_view(target).substr(q + 1);
  while (!s.empty()) {
    const auto amp = s.find('&');
    const std::string_view kv = s.substr(0, amp);
    if (kv.size() > key.size() && kv.substr(0, key.size()) == key && kv[key.size()] == '=') return std::string(kv.substr(key.size() + 1));
    if (amp == std::string_view::npos) break;
    s.remove_prefix(amp + 1);
  }
  return {};
}

std::optional<double> number_param(const std::string& target, const std::string& key) {
  const std::string v = query_param(target, key);
  if (v.empty() || v.size() > 32) return std::nullopt;
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  if (end != v.c_str() + v.size() || !std::isfinite(d)) return std::nullopt;
  return d;
}

/// The body of a POST as a JSON object with exactly `fields`; an error message otherwise.
std::variant<json, std::string> parse_body(const std::string& body, const std::vector<std::string>& fields) {
  const json j = json::parse(body, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return std::string("the body is not a JSON object");
  if (j.size() != fields.size()) return std::string("the body must have exactly the fields: ") + json(fields).dump();
  for (const auto& f : fields)
    if (!j.contains(f)) return "the body lacks \"" + f + "\"";
  return j;
}

/// A session's frames for playback: assembled as the pipeline does, at most `rate` per second.
struct Recording {
  replay::Session session;
  std::string path;
  double start = 0.0, end = 0.0;  ///< host time of the first and last sample
  std::vector<RigFrame> frames;

  Recording(const std::string& p, const PipelineConfig& cfg, double rate) : path(p) {
    auto rs = replay::read_session(p);
    if (!rs) throw BisectorError(rs.error());
    if (rs->damage) spdlog::warn("{}: damaged at byte {} ({}), showing what came before", p, rs->damage->offset, rs->damage->reason);
    session = std::move(rs->session);
    if (session.samples.empty()) throw BisectorError(Error{"the session has no samples", p, {}, {}});
    start = replay::session_start(session);
    end = session.samples.back().host_time;
    pipeline::FrameAssembler as(session.rig, cfg.live);
    std::vector<RigFrame> out;
    double last = -1e300;
    auto keep = [&] {
      for (RigFrame& f : out)
        if (f.time - last >= 0.9 / rate) {  // a source at the rate itself keeps every frame, jitter and all
          last = f.time;
          frames.push_back(std::move(f));
        }
      out.clear();
    };
    for (const auto& s : session.samples) {
      as.push(s, out);
      keep();
    }
    as.finish(out);
    keep();
  }

  /// Poses frames of [t0, t1] (host time) back to back, 460 bytes each, times relative to start.
  std::string poses(double t0, double t1) const {
    std::string out;
    for (const RigFrame& f : frames) {
      if (f.time < t0 || f.time > t1) continue;
      PosesFrame p = poses_frame(f);
      p.time = f.time - start;
      out += encode(p);
    }
    return out;
  }

  const RigFrame* nearest(double t) const {
    if (frames.empty()) return nullptr;
    auto it = std::lower_bound(frames.begin(), frames.end(), t, [](const RigFrame& f, double v) { return f.time < v; });
    if (it == frames.end()) return &frames.back();
    if (it != frames.begin() && t - std::prev(it)->time < it->time - t) --it;
    return &*it;
  }

  json annotations() const {
    json a = json::array();
    for (const auto& x : session.annotations)
      a.push_back({{"id", x.id}, {"label", x.label}, {"start", x.start - start}, {"end", x.end - start}, {"object", x.object}});
    return a;
  }
};

/// "replay:PATH?..." -> PATH; empty for other sources (no recording to play).
std::string recording_of(const std::string& source) {
  const std::string prefix = "replay:";
  if (source.rfind(prefix, 0) != 0) return {};
  return source.substr(prefix.size(), source.find('?') - prefix.size());
}

}  // namespace

struct Viewer::Impl {
  ViewerOptions opts;
  std::mutex mu;  // the API runs on the server's thread, the recognizer on its own
  std::optional<Recording> rec;                 // viewer
  std::optional<pipeline::FeatureEngine> engine;
  std::map<std::string, std::shared_ptr<Recording>> recordings;  // review, by path
  std::optional<json> events;                   // viewer: once recognised
  std::string events_error;
  std::thread recognizer;
  std::optional<Outgoing> mesh;
  Server* server = nullptr;
  live::OnlinePipeline* running = nullptr;  // under mu: the recognizer's run, to stop it
  bool stopping = false;

  json hello() {
    std::lock_guard lock(mu);
    json h = {{"type", "hello"}, {"schema", kSchemaVersion}, {"mode", opts.session.empty() ? "review" : "viewer"}};
    if (rec) {
      h["source"] = opts.session;
      h["rig"] = rig_json(rec->session.rig);
    } else {
      h["source"] = opts.db;
      h["rig"] = rig_json(default_rig());
    }
    return h;
  }

  json session_json() {
    std::lock_guard lock(mu);
    json e = events ? *events : json(nullptr);
    return {{"path", opts.session},
            {"duration", rec->end - rec->start},
            {"frames", rec->frames.size()},
            {"annotations", rec->annotations()},
            {"events", e},
            {"events_pending", !events && events_error.empty() && !opts.db.empty()},
            {"events_error", events_error}};
  }

  void recognise() {
    json out = json::array();
    try {
      live::OnlineRunOptions o;
      o.source = "replay:" + opts.session + "?factor=0";
      o.db_path = opts.db;
      o.cfg = opts.cfg;
      o.console = false;
      o.log_to_db = false;
      o.handle_signals = false;
      o.on_start = [this](live::OnlinePipeline& p) {
        std::lock_guard lock(mu);
        running = &p;
        if (stopping) p.stop();
      };
      const auto r = live::run_online(o);
      {
        std::lock_guard lock(mu);
        running = nullptr;
      }
      for (const auto& e : r.events)
        out.push_back({{"label", e.label}, {"start", e.start_time - rec->start}, {"end", e.end_time - rec->start}, {"score", e.score}});
      std::lock_guard lock(mu);
      events = out;
    } catch (const std::exception& e) {
      std::lock_guard lock(mu);
      running = nullptr;
      events_error = e.what();
      spdlog::warn("view: recognising {} failed: {}", opts.session, e.what());
    }
    std::lock_guard lock(mu);
    if (server && !stopping) server->publish(text_message(json{{"type", "events"}, {"events", out}, {"error", events_error}}.dump()));
  }

  ApiResponse viewer_api(const ApiRequest& r, const std::string& path) {
    if (r.method == "GET" && path == "/api/session") return reply(session_json());
    if (r.method == "GET" && path == "/api/frames") {
      std::lock_guard lock(mu);
      return {200, rec->poses(rec->start - 1, rec->end + 1), "application/octet-stream"};
    }
    if (r.method == "GET" && path == "/api/ibs") {
      const auto t = number_param(r.target, "t");
      const auto level = number_param(r.target, "level");
      if (!t || !level || *level < 0 || *level > 4 || *level != std::floor(*level))
        return error_reply(400, "/api/ibs needs t (seconds) and level (0..4)");
      std::lock_guard lock(mu);
      const RigFrame* f = rec->nearest(rec->start + *t);
      if (!engine) engine.emplace(rec->session.rig, opts.cfg);
      const auto a = engine->analyse(*f);
      if (!a.feature.valid) return error_reply(422, "no IBS at this frame: " + a.feature.invalid_reason);
      IbsFrame m = ibs_frame(a, engine->body(), static_cast<int>(*level), 1u << 20);
      m.time = f->time - rec->start;
      return {200, encode(m), "application/octet-stream"};
    }
    if (r.method == "POST" && path == "/api/annotate") {
      auto b = parse_body(r.body, {"start", "end", "label"});
      if (auto* why = std::get_if<std::string>(&b)) return error_reply(400, *why);
      const json& j = std::get<json>(b);
      if (!j["start"].is_number() || !j["end"].is_number() || !j["label"].is_string())
        return error_reply(400, "start and end are numbers (s), label a string");
      const double s = j["start"].get<double>(), e = j["end"].get<double>();
      const std::string label = j["label"].get<std::string>();
      std::lock_guard lock(mu);
      const double dur = rec->end - rec->start;
      if (!std::isfinite(s) || !std::isfinite(e) || s < 0 || e > dur + 1e-6 || !(e > s))
        return error_reply(400, "the range must lie in 0.." + std::to_string(dur) + " s and end after it starts");
      if (!valid_label(label)) return error_reply(400, "a label is a letter then up to 63 of A-Z a-z 0-9 _ : . -");
      // The append-only path of `bisector annotate --segment`.
      replay::Annotation an;
      an.start = rec->start + s;
      an.end = rec->start + e;
      an.label = label;
      an.object = rec->session.rig.object ? rec->session.rig.object->name : std::string();
      auto id = replay::append_annotation(opts.session, an);
      if (!id) return error_reply(500, id.error().to_string());
      an.id = *id;
      rec->session.annotations.push_back(an);
      spdlog::info("view: labelled {:.3f}-{:.3f} s of {} as {} (segment #{})", s, e, opts.session, label, *id);
      return reply({{"id", *id}, {"annotations", rec->annotations()}});
    }
    return error_reply(404, "no such request in viewer mode");
  }

  std::shared_ptr<Recording> recording(const std::string& p) {
    auto it = recordings.find(p);
    if (it != recordings.end()) return it->second;
    auto r = std::make_shared<Recording>(p, opts.cfg, opts.frame_rate);
    recordings[p] = r;
    return r;
  }

  recognizer::Database open_db() {
    if (!recognizer::Database::is_server_target(opts.db) && !std::filesystem::exists(opts.db))
      throw BisectorError(Error{"no such database", opts.db, {}, {}});
    auto db = recognizer::Database::open(opts.db);
    if (!db) throw BisectorError(db.error());
    return std::move(db.value());
  }

  std::optional<recognizer::LoggedInteraction> find_log(recognizer::Database& db, int64_t id) {
    auto log = db.list_log();
    if (!log) throw BisectorError(log.error());
    for (auto& e : *log)
      if (e.id == id) return e;
    return std::nullopt;
  }

  // The review's two writes: each exactly what its `bisector db` command does.
  ApiResponse review_command(recognizer::Database& db, const ApiRequest& r, const std::string& path) {
    if (path == "/api/promote") {
      auto q = parse_promote_request(r.body);
      if (!q) return error_reply(400, q.error().to_string());
      // The path of `bisector db promote ID --class C`.
      auto clip = db.promote(q->id, q->label);
      if (!clip) return error_reply(409, clip.error().to_string());
      spdlog::info("view: logged interaction {} promoted to clip {} ({})", q->id, *clip, q->label);
      return reply({{"id", q->id}, {"clip", *clip}, {"label", q->label}});
    }
    if (path == "/api/reject") {
      auto q = parse_reject_request(r.body);
      if (!q) return error_reply(400, q.error().to_string());
      // The path of `bisector db reject ID --reason R`.
      if (auto st = db.reject_logged(q->id, q->reason); !st) return error_reply(409, st.error().to_string());
      spdlog::info("view: logged interaction {} rejected{}{}", q->id, q->reason.empty() ? "" : ": ", q->reason);
      return reply({{"id", q->id}, {"state", "rejected"}, {"reason", q->reason}});
    }
    return error_reply(404, "no such request in review mode");
  }

  ApiResponse review_api(const ApiRequest& r, const std::string& path) {
    std::lock_guard lock(mu);
    auto db = open_db();
    if (r.method == "GET" && path == "/api/log") {
      auto log = db.list_log();
      if (!log) return error_reply(500, log.error().to_string());
      auto info = db.info();
      json classes = json::array();
      if (info)
        for (const auto& [l, t] : info->thresholds) classes.push_back(l);
      json rows = json::array();
      for (const auto& e : *log) {
        const std::string recp = recording_of(e.source);
        rows.push_back({{"id", e.id},
                        {"label", e.label},
                        {"start", e.start},
                        {"end", e.end},
                        {"score", e.score},
                        {"best_clip", e.best_clip ? json(*e.best_clip) : json(nullptr)},
                        {"promoted_clip", e.promoted_clip ? json(*e.promoted_clip) : json(nullptr)},
                        {"state", recognizer::to_string(recognizer::log_state(e))},
                        {"reject_reason", e.reject_reason},
                        {"source", e.source},
                        {"playable", !recp.empty() && std::filesystem::exists(recp)}});
      }
      return reply({{"log", rows}, {"classes", classes}});
    }
    if (r.method == "GET" && path == "/api/log/frames") {
      const auto id = number_param(r.target, "id");
      if (!id || *id != std::floor(*id)) return error_reply(400, "/api/log/frames needs id");
      auto e = find_log(db, static_cast<int64_t>(*id));
      if (!e) return error_reply(404, "no logged interaction " + std::to_string(static_cast<int64_t>(*id)));
      const std::string recp = recording_of(e->source);
      if (recp.empty() || !std::filesystem::exists(recp)) return error_reply(404, "its recording (" + e->source + ") is not here");
      auto rec = recording(recp);
      // A second either side of the interaction, times relative to its start.
      std::string bytes;
      for (const RigFrame& f : rec->frames) {
        if (f.time < e->start - 1 || f.time > e->end + 1) continue;
        PosesFrame p = poses_frame(f);
        p.time = f.time - e->start;
        bytes += encode(p);
      }
      return {200, std::move(bytes), "application/octet-stream"};
    }
    if (r.method == "GET" && (path == "/api/log/rig" || path == "/api/log/mesh")) {
      // The rig and object of the recording a logged interaction came from.
      const auto id = number_param(r.target, "id");
      if (!id || *id != std::floor(*id)) return error_reply(400, path + " needs id");
      auto e = find_log(db, static_cast<int64_t>(*id));
      if (!e) return error_reply(404, "no logged interaction " + std::to_string(static_cast<int64_t>(*id)));
      const std::string recp = recording_of(e->source);
      if (recp.empty() || !std::filesystem::exists(recp)) return error_reply(404, "its recording (" + e->source + ") is not here");
      const RigConfig& rig = recording(recp)->session.rig;
      if (path == "/api/log/rig") return reply(rig_json(rig));
      if (!rig.object) return error_reply(404, "the recording has no object");
      auto mesh = pipeline::load_mesh(resolve_mesh(rig), rig.object->mesh_scale);
      if (!mesh) return error_reply(404, mesh.error().to_string());
      return {200, encode(mesh_frame(*mesh)), "application/octet-stream"};
    }
    if (r.method == "POST") return review_command(db, r, path);
    return error_reply(404, "no such request in review mode");
  }
};

Viewer::Viewer(ViewerOptions opts) : impl_(std::make_unique<Impl>()) {
  impl_->opts = std::move(opts);
  if (!impl_->opts.session.empty()) {
    impl_->rec.emplace(impl_->opts.session, impl_->opts.cfg, impl_->opts.frame_rate);
    const RigConfig& rig = impl_->rec->session.rig;
    if (rig.object) {
      auto mesh = pipeline::load_mesh(resolve_mesh(rig), rig.object->mesh_scale);
      if (mesh) impl_->mesh = binary_message(encode(mesh_frame(*mesh)));
      else spdlog::warn("view: the page gets no object mesh: {}", mesh.error().to_string());
    }
  } else {
    if (impl_->opts.db.empty()) throw BisectorError("view: give a session file, or --db for review");
    (void)impl_->open_db();  // fails now, naming it, rather than on the first request
  }
}

Viewer::~Viewer() { shutdown(); }

void Viewer::shutdown() {
  {
    std::lock_guard lock(impl_->mu);
    impl_->stopping = true;
    if (impl_->running) impl_->running->stop();
  }
  if (impl_->recognizer.joinable()) impl_->recognizer.join();
  impl_->server = nullptr;
}

std::string Viewer::mode() const { return impl_->opts.session.empty() ? "review" : "viewer"; }

void Viewer::attach(ServerOptions& so) {
  Impl& m = *impl_;
  so.on_connect = [&m] {
    std::vector<Outgoing> out{text_message(m.hello().dump())};
    if (m.mesh) out.push_back(*m.mesh);
    return out;
  };
  so.api = [&m](const ApiRequest& r) {
    const std::string path = r.target.substr(0, r.target.find('?'));
    return m.rec ? m.viewer_api(r, path) : m.review_api(r, path);
  };
}

void Viewer::started(Server& s) {
  impl_->server = &s;
  if (impl_->rec && !impl_->opts.db.empty()) impl_->recognizer = std::thread([this] { impl_->recognise(); });
}

}  // namespace bisector::monitor
