// Console, JSON-lines and database sinks of the live pipeline.
#include <bisector/live/sinks.h>

#include <bisector/decimal.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <unistd.h>

namespace bisector::live {

namespace {
using Json = nlohmann::ordered_json;

std::string line(const Json& j) { return j.dump(-1, ' ', false, Json::error_handler_t::replace); }
}  // namespace

std::string event_json(const recognizer::InteractionEvent& e) {
  Json j;
  j["type"] = "interaction";
  j["label"] = e.label;
  j["object"] = e.object;
  j["start"] = rounded(e.start_time, 4);
  j["end"] = rounded(e.end_time, 4);
  j["emitted_at"] = rounded(e.emitted_at, 4);
  j["distance"] = e.distance;
  j["score"] = rounded(e.score, 4);
  j["best_clip"] = e.best_clip;
  j["start_frame"] = e.start_frame;
  j["end_frame"] = e.end_frame;
  j["keyframes"] = e.keyframes.size();
  return line(j);
}

std::string provisional_json(const recognizer::ProvisionalLabel& p) {
  Json j;
  j["type"] = "provisional";
  j["time"] = rounded(p.time, 4);
  j["label"] = p.label.empty() ? Json(nullptr) : Json(p.label);
  j["score"] = rounded(p.score, 4);
  j["clip"] = p.clip;
  return line(j);
}

std::string counters_text(const LiveCounters& c) {
  return fmt::format(
      "samples {}  frames {} (invalid {}, held poses {}, rejected poses {})\n"
      "features {} (invalid {}), decimated {}, dropped {}, key-frames {}, events {}\n"
      "source resyncs {}, device frames lost {}\n"
      "stream {:.2f} s in {:.2f} s wall ({:.1f}x real time)\n"
      "latency sample->feature: median {:.1f} ms, p99 {:.1f} ms (n={})\n"
      "latency key-frame->event: median {:.1f} ms, p99 {:.1f} ms (n={})",
      c.samples, c.frames, c.invalid_frames, c.held_poses, c.rejected_poses, c.features,
      c.invalid_features, c.decimated, c.dropped, c.keyframes, c.events, c.resyncs,
      c.device_dropped_frames, c.stream_seconds, c.wall_seconds,
      c.wall_seconds > 0 ? c.stream_seconds / c.wall_seconds : 0.0, c.feature_latency.p50_ms,
      c.feature_latency.p99_ms, c.feature_latency.count, c.event_latency.p50_ms,
      c.event_latency.p99_ms, c.event_latency.count);
}

// ---------------------------------------------------------------- console

ConsoleSink::ConsoleSink(std::FILE* out, bool status_line)
    : out_(out), status_(status_line && isatty(fileno(out))) {}

void ConsoleSink::clear_status() {
  if (status_shown_) std::fputs("\r\033[K", out_);
  status_shown_ = false;
}

void ConsoleSink::on_event(const recognizer::InteractionEvent& e) {
  clear_status();
  std::fprintf(out_, "[%8.2f s] %-10s %6.2f - %6.2f s  (object %s, score %.2f, best clip #%lld)\n",
               e.emitted_at, e.label.c_str(), e.start_time, e.end_time,
               e.object.empty() ? "?" : e.object.c_str(), e.score, static_cast<long long>(e.best_clip));
  std::fflush(out_);
}

void ConsoleSink::on_tick(const Tick& t) {
  if (!status_) return;
  std::string cand = t.candidate ? fmt::format("{} {:.2f}", t.candidate->label, t.candidate->score) : "-";
  std::fprintf(out_, "\r\033[K t=%7.2f s  best: %-18s  features %llu  key-frames %llu  dropped %llu",
               t.stream_time, cand.c_str(), static_cast<unsigned long long>(t.counters.features),
               static_cast<unsigned long long>(t.counters.keyframes),
               static_cast<unsigned long long>(t.counters.dropped));
  if (more_)
    if (const auto m = more_(); !m.empty()) std::fprintf(out_, "  %s", m.c_str());
  std::fflush(out_);
  status_shown_ = true;
}

void ConsoleSink::close(const LiveCounters&) {
  clear_status();
  std::fflush(out_);
}

// ---------------------------------------------------------------- JSON lines

JsonLinesSink::JsonLinesSink(const std::string& path, bool features) : features_(features) {
  if (path == "-") {
    f_ = stdout;
  } else {
    f_ = std::fopen(path.c_str(), "w");
    if (!f_) throw BisectorError(Error{"cannot create JSON output", path, {}, {}});
    own_ = true;
  }
}

JsonLinesSink::~JsonLinesSink() {
  if (own_ && f_) std::fclose(f_);
}

void JsonLinesSink::on_event(const recognizer::InteractionEvent& e) {
  std::fprintf(f_, "%s\n", event_json(e).c_str());
  std::fflush(f_);
}

void JsonLinesSink::on_provisional(const recognizer::ProvisionalLabel& p) {
  std::fprintf(f_, "%s\n", provisional_json(p).c_str());
  std::fflush(f_);
}

void JsonLinesSink::on_feature(const pipeline::FrameFeature& f) {
  if (!features_) return;
  Json j;
  j["type"] = "feature";
  j["time"] = rounded(f.time, 4);
  j["frame"] = f.frame_no;
  j["valid"] = f.valid;
  j["ridges"] = f.ibs.ridges;
  j["ibs_area"] = rounded(f.ibs.area, 5);
  j["body_sites"] = f.ibs.body_sites;
  j["culled"] = f.ibs.culled_sites;
  std::fprintf(f_, "%s\n", line(j).c_str());
}

void JsonLinesSink::close(const LiveCounters& c) {
  Json j;
  j["type"] = "summary";
  j["samples"] = c.samples;
  j["frames"] = c.frames;
  j["features"] = c.features;
  j["decimated"] = c.decimated;
  j["dropped"] = c.dropped;
  j["keyframes"] = c.keyframes;
  j["events"] = c.events;
  j["stream_seconds"] = rounded(c.stream_seconds, 3);
  j["wall_seconds"] = rounded(c.wall_seconds, 3);
  j["feature_latency_p50_ms"] = rounded(c.feature_latency.p50_ms, 2);
  j["feature_latency_p99_ms"] = rounded(c.feature_latency.p99_ms, 2);
  std::fprintf(f_, "%s\n", line(j).c_str());
  std::fflush(f_);
  if (own_) {
    std::fclose(f_);
    f_ = nullptr;
    own_ = false;
  }
}

// ---------------------------------------------------------------- database

DatabaseLogSink::DatabaseLogSink(std::string db_target, std::string source_name,
                                 recognizer::LogWriterOptions opts, double close_timeout_s)
    : source_(std::move(source_name)),
      close_timeout_s_(close_timeout_s),
      writer_(std::move(db_target), std::move(opts)) {}

void DatabaseLogSink::on_event(const recognizer::InteractionEvent& e) {
  recognizer::LoggedInteraction li;
  li.label = e.label;
  li.start = e.start_time;
  li.end = e.end_time;
  li.score = e.distance;
  li.best_clip = e.best_clip;
  li.source = source_;
  li.frame_begin = static_cast<int64_t>(e.start_frame);
  li.frame_end = static_cast<int64_t>(e.end_frame);
  for (const auto& k : e.keyframes) li.keyframes.push_back(k.feature);
  writer_.submit(std::move(li));
}

std::string DatabaseLogSink::status_text() const {
  const auto st = writer_.status();
  if (st.pending() == 0) return {};
  return fmt::format("log: {} pending{}", st.pending(), st.reachable ? "" : " (database unreachable)");
}

void DatabaseLogSink::close(const LiveCounters&) {
  const auto st = writer_.close(close_timeout_s_);
  if (st.pending() == 0)
    spdlog::info("interaction log: {} interactions written", st.written);
}

}  // namespace bisector::live
