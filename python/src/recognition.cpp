// Recognition: key-frames and DTW over feature sequences under a feature method, the
// interaction database (clips, the interaction log) and retrieval queries
// (recognizer/retrieval.h, database.h, query.h).
#include <bisector/recognizer/database.h>
#include <bisector/recognizer/query.h>
#include <bisector/recognizer/retrieval.h>

#include <optional>

#include "common.h"

namespace bisector::python {
namespace {

std::vector<recognizer::MethodFrame> method_frames(const recognizer::FeatureMethod& method,
                                                   const std::vector<Feature>& fs) {
  std::vector<recognizer::MethodFrame> out;
  out.reserve(fs.size());
  static const RigConfig no_rig;  // live feature frames carry none (IBS methods need none)
  for (const auto& f : fs)
    out.push_back(method.compute(f.frame.frame, f.frame.rig ? *f.frame.rig : no_rig, &f.f));
  return out;
}

recognizer::Sequence sequence_of(const recognizer::FeatureMethod& method,
                                 const std::vector<Feature>& fs) {
  std::vector<std::vector<float>> rows;
  for (auto& mf : method_frames(method, fs))
    if (mf.valid) rows.push_back(std::move(mf.flat));
  if (rows.empty())
    throw BisectorError("no frame of the sequence has a valid " + method.name() + " feature");
  return recognizer::Sequence::from(rows);
}

py::dict hit_dict(const recognizer::QueryHit& h) {
  py::dict d;
  d["rank"] = h.rank;
  d["clip"] = h.clip;
  d["class"] = h.label;
  d["object"] = h.object;
  d["distance"] = h.distance;
  d["session"] = h.session;
  d["segment"] = h.segment;
  if (h.keyframe >= 0) {
    d["keyframe"] = h.keyframe;
    d["keyframe_time"] = h.keyframe_time;
  }
  return d;
}

// A database handle: one SQLite connection, used under the GIL (so by one thread at a time).
struct Db {
  std::string path;
  std::optional<recognizer::Database> db;
  recognizer::Database& get() { return *db; }
};

py::list query(const std::string& db, const std::string& session, const std::string& frame,
               int segment, int k, const std::string& method, const ConfigPtr& cfg, int threads,
               bool brute_force, double rate) {
  recognizer::QueryOptions o;
  o.db = db;
  o.session = session;
  o.frame = frame;
  o.segment = segment;
  o.k = k;
  o.method = method;
  o.config = config_or_default(cfg)->cfg;
  o.threads = threads;
  o.brute_force = brute_force;
  o.rate = rate;
  recognizer::QueryResult r;
  {
    py::gil_scoped_release nogil;
    r = recognizer::run_query(o);
  }
  py::list l;
  for (const auto& h : r.hits) l.append(hit_dict(h));
  return l;
}

py::dict logged_dict(const recognizer::LoggedInteraction& e) {
  py::dict d;
  d["id"] = e.id;
  d["class"] = e.label;
  d["start"] = e.start;
  d["end"] = e.end;
  d["score"] = e.score;
  d["best_clip"] = e.best_clip ? py::object(py::int_(*e.best_clip)) : py::object(py::none());
  d["source"] = e.source;
  d["frame_begin"] = e.frame_begin;
  d["frame_end"] = e.frame_end;
  d["method"] = e.method;
  d["keyframes"] = e.keyframes.size();
  d["created_at"] = e.created_at;
  d["promoted_clip"] =
      e.promoted_clip ? py::object(py::int_(*e.promoted_clip)) : py::object(py::none());
  d["state"] = recognizer::to_string(recognizer::log_state(e));
  d["reject_reason"] = e.reject_reason;
  return d;
}

}  // namespace

void init_recognition(py::module_& m) {
  m.attr("method_names") = py::cast(recognizer::method_names());

  m.def(
      "keyframes",
      [](const std::vector<Feature>& fs, const std::string& method, const ConfigPtr& cfg) {
        const auto meth = recognizer::make_method(method, config_or_default(cfg)->cfg);
        const auto r = recognizer::select_method_keyframes(*meth, method_frames(*meth, fs));
        return r.indices;
      },
      py::arg("features"), py::arg("method") = std::string(recognizer::kDefaultMethod),
      py::arg("config") = nullptr,
      "Key-frames of a run of features (paper §4.1, the method's distance and threshold): their "
      "indices into `features`, ascending; invalid features are never key-frames.");

  m.def(
      "state_vectors",
      [](const std::vector<Feature>& fs, const std::string& method, const ConfigPtr& cfg) {
        const auto meth = recognizer::make_method(method, config_or_default(cfg)->cfg);
        const auto seq = sequence_of(*meth, fs);
        std::vector<float> data(seq.data);
        return owned_array(std::move(data), {seq.frames, seq.dim});
      },
      py::arg("features"), py::arg("method") = std::string(recognizer::kDefaultMethod),
      py::arg("config") = nullptr,
      "The method's state vectors of the valid features, (K, dim) float32");

  m.def(
      "dtw_distance",
      [](const std::vector<Feature>& a, const std::vector<Feature>& b, const std::string& method,
         const ConfigPtr& cfg, std::optional<double> window) {
        const auto c = config_or_default(cfg);
        const auto meth = recognizer::make_method(method, c->cfg);
        const auto sa = sequence_of(*meth, a), sb = sequence_of(*meth, b);
        py::gil_scoped_release nogil;
        return recognizer::sequence_distance(*meth, sa, sb,
                                             window.value_or(c->cfg.dtw.window_fraction));
      },
      py::arg("a"), py::arg("b"), py::arg("method") = std::string(recognizer::kDefaultMethod),
      py::arg("config") = nullptr, py::arg("window") = py::none(),
      "DTW distance of two feature sequences (usually their key-frames) under the method's frame "
      "distance, normalised by n + m (recognizer/dtw.h); window: Sakoe-Chiba band fraction "
      "(default "
      "the config's)");

  m.def("query", &query, py::arg("db"), py::arg("session") = "", py::arg("frame") = "",
        py::arg("segment") = -2, py::arg("k") = 10,
        py::arg("method") = std::string(recognizer::kDefaultMethod), py::arg("config") = nullptr,
        py::arg("threads") = 0, py::arg("brute_force") = false, py::arg("rate") = -1.0,
        "What `bisector query --json` lists under \"results\": one dict per clip (rank, clip, "
        "class, object, distance, session, segment; frame queries also keyframe, keyframe_time). "
        "Give session=FILE (segment: -2 the first labelled one or the whole session, -1 the whole "
        "session) or frame='FILE:N'. The GIL is released while it runs.");

  py::class_<Db, std::shared_ptr<Db>>(m, "Database",
                                      "An interaction database (from `bisector index`).")
      .def(py::init([](const std::string& path, bool read_only) {
             auto d = std::make_shared<Db>();
             d->path = path;
             d->db.emplace(unwrap(read_only ? recognizer::Database::open_read_only(path)
                                            : recognizer::Database::open(path)));
             return d;
           }),
           py::arg("path"), py::arg("read_only") = false,
           "Opens (or, unless read_only, creates) the database")
      .def_property_readonly("path", [](const Db& d) { return d.path; })
      .def(
          "info",
          [](Db& d) {
            const auto in = unwrap(d.get().info());
            py::dict r;
            r["schema_version"] = in.schema_version;
            r["clips"] = in.clips;
            r["clip_count"] = in.clip_count;
            r["clips_by_object"] = in.clips_by_object;
            r["sessions_indexed"] = in.sessions_indexed;
            r["sessions_failed"] = in.sessions_failed;
            r["log_entries"] = in.log_entries;
            r["log_promoted"] = in.log_promoted;
            r["log_rejected"] = in.log_rejected;
            r["thresholds"] = in.thresholds;
            r["meta"] = in.meta;
            return r;
          },
          "What `bisector info DB` reports (clip counts per method and class, thresholds, ...)")
      .def(
          "clips",
          [](Db& d, const std::string& method) {
            py::list l;
            for (const auto& c : unwrap(d.get().clip_records(method))) {
              py::dict x;
              x["id"] = c.id, x["class"] = c.label, x["object"] = c.object,
              x["session"] = c.session_path;
              x["segment"] = c.segment, x["frame_begin"] = c.frame_begin,
              x["frame_end"] = c.frame_end;
              x["start"] = c.start, x["end"] = c.end;
              if (!c.keyframes.empty()) {
                x["keyframe_indices"] = c.keyframes[0].indices;
                x["keyframe_times"] = c.keyframes[0].times;
              }
              l.append(x);
            }
            return l;
          },
          py::arg("method") = std::string(recognizer::kDefaultMethod),
          "The clips indexed with `method`, by id")
      .def(
          "log",
          [](Db& d, int limit) {
            py::list l;
            for (const auto& e : unwrap(d.get().list_log(limit))) l.append(logged_dict(e));
            return l;
          },
          py::arg("limit") = 0, "The interaction log (newest first), as `bisector db list-log`")
      .def(
          "promote",
          [](Db& d, int64_t id, const std::string& label) {
            return unwrap(d.get().promote(id, label));
          },
          py::arg("log_id"), py::arg("label"),
          "Makes logged interaction `log_id` a clip of class `label`")
      .def(
          "reject",
          [](Db& d, int64_t id, const std::string& reason) {
            if (auto st = d.get().reject_logged(id, reason); !st.ok()) throw BisectorError(st.error());
          },
          py::arg("log_id"), py::arg("reason") = std::string(),
          "Marks logged interaction `log_id` rejected, as `bisector db reject`")
      .def(
          "query",
          [](const Db& d, const std::string& session, const std::string& frame, int segment, int k,
             const std::string& method, const ConfigPtr& cfg, int threads, bool brute_force,
             double rate) {
            return query(d.path, session, frame, segment, k, method, cfg, threads, brute_force,
                         rate);
          },
          py::arg("session") = "", py::arg("frame") = "", py::arg("segment") = -2,
          py::arg("k") = 10, py::arg("method") = std::string(recognizer::kDefaultMethod),
          py::arg("config") = nullptr, py::arg("threads") = 0, py::arg("brute_force") = false,
          py::arg("rate") = -1.0, "bisector.query() on this database");
}

}  // namespace bisector::python
