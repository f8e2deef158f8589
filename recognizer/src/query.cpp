// run_query(): `bisector query`'s work, over the index's own steps (indexer.h, retrieval.h).
#include <bisector/recognizer/database.h>
#include <bisector/recognizer/indexer.h>
#include <bisector/recognizer/query.h>
#include <bisector/recognizer/retrieval.h>

#include <filesystem>

namespace bisector::recognizer {

QueryResult run_query(const QueryOptions& a) {
  if (a.session.empty() == a.frame.empty())
    throw BisectorError("give exactly one of --session FILE or --frame FILE:N");
  const PipelineConfig& cfg = a.config;
  const auto method = make_method(a.method, cfg);
  if (!Database::is_server_target(a.db) && !std::filesystem::exists(a.db))
    throw BisectorError(Error{"no such database", a.db, {}, {}});
  auto db = Database::open(a.db);
  if (!db.ok()) throw BisectorError(db.error());
  auto recs = db->clip_records(method->name());
  if (!recs.ok()) throw BisectorError(recs.error());
  if (recs->empty())
    throw BisectorError(
        Error{"the database has no clips of method " + method->name(), a.db, {}, {}});
  std::vector<Sequence> seqs;
  for (const auto& r : *recs) {
    auto s = sequence_of(*method, r);
    if (!s.ok()) throw BisectorError(s.error());
    seqs.push_back(std::move(s.value()));
  }
  IndexOptions opts;
  opts.config = cfg;
  opts.threads = a.threads;
  opts.rate = a.rate;
  if (opts.rate < 0) {
    auto stored = indexed_rate(*db);
    if (!stored.ok()) throw BisectorError(stored.error());
    if (stored->has_value()) opts.rate = **stored;
  }
  EngineCache engines(cfg);
  struct Row {
    size_t clip;
    double distance;
    int keyframe = -1;
  };
  std::vector<Row> rows;
  QueryResult out;
  out.method = method->name();
  out.candidates = seqs.size();
  SearchStats st;
  if (!a.session.empty()) {
    out.mode = "motion";
    auto s = load_session(a.session, cfg);
    if (!s.ok()) throw BisectorError(s.error());
    int seg = a.segment;
    if (seg == -2) seg = s->read.session.annotations.empty() ? -1 : 0;
    auto q = query_sequence(*s, seg, *method, engines, opts);
    if (!q.ok()) throw BisectorError(q.error());
    const auto nn = a.brute_force
                        ? knn_brute_force(*method, *q, seqs, a.k, cfg.dtw.window_fraction, &st)
                        : knn_pruned(*method, *q, seqs, a.k, cfg.dtw.window_fraction, &st);
    for (const auto& n : nn) rows.push_back({n.index, n.distance});
    out.query = a.session +
                (seg >= 0 ? " segment " + std::to_string(seg) + " (" +
                                s->read.session.annotations[seg].label + ")"
                          : " (whole session)") +
                ", " + std::to_string(q->frames) + " key-frames";
  } else {
    out.mode = "frame";
    const auto colon = a.frame.rfind(':');
    if (colon == std::string::npos) throw BisectorError("--frame wants FILE:N (N = frame index)");
    const std::string file = a.frame.substr(0, colon);
    long n = -1;
    try {
      n = std::stol(a.frame.substr(colon + 1));
    } catch (const std::exception&) {
    }
    auto s = load_session(file, cfg);
    if (!s.ok()) throw BisectorError(s.error());
    if (n < 0 || n >= static_cast<long>(s->frames.size()))
      throw BisectorError(Error{"frame " + a.frame.substr(colon + 1) + " is not in 0.." +
                                    std::to_string(static_cast<long>(s->frames.size()) - 1),
                                file,
                                {},
                                {}});
    const auto mf =
        compute_method_frames({method.get()}, s->frames, {static_cast<int>(n)}, s->read.session.rig,
                              method->uses_ibs() ? &engines.get(s->read.session.rig) : nullptr, 1);
    if (!mf[0][0].valid)
      throw BisectorError(Error{"frame " + std::to_string(n) + " has no valid " + method->name() +
                                    " feature" +
                                    (mf[0][0].ibs ? ": " + mf[0][0].ibs->invalid_reason : ""),
                                file,
                                {},
                                {}});
    for (const auto& m : frame_retrieval(*method, mf[0][0].flat.data(), seqs, a.k))
      rows.push_back({m.index, m.distance, m.keyframe});
    out.query = file + " frame " + std::to_string(n);
  }
  out.dtw_evaluations = st.dtw_started;
  for (size_t i = 0; i < rows.size(); ++i) {
    const auto& r = (*recs)[rows[i].clip];
    QueryHit h;
    h.rank = i + 1;
    h.clip = r.id;
    h.label = r.label;
    h.object = r.object;
    h.session = r.session_path;
    h.segment = r.segment;
    h.distance = rows[i].distance;
    h.keyframe = rows[i].keyframe;
    if (h.keyframe >= 0) {
      const auto& k = r.keyframes[0];
      h.keyframe_time = h.keyframe < static_cast<int>(k.times.size()) ? k.times[h.keyframe] : 0.0;
    }
    out.hits.push_back(std::move(h));
  }
  return out;
}

}  // namespace bisector::recognizer
