// Batch indexing of sessions into the database.
#include <bisector/recognizer/indexer.h>

#include <bisector/pipeline/frame_assembly.h>

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

namespace bisector::recognizer {

void parallel_for(size_t n, int threads, const std::function<void(size_t)>& fn) {
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = static_cast<int>(std::min<size_t>(threads, std::max<size_t>(n, 1)));
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i; (i = next++) < n;) fn(i);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
}

const pipeline::FeatureEngine& EngineCache::get(const RigConfig& rig) {
  // Body sizes and the object (mesh file, scale) are what an engine samples.
  std::string key = rig_to_toml(rig) + "\nmesh=" + (rig.object ? resolve_mesh(rig) : "");
  std::lock_guard<std::mutex> lock(mu_);
  auto it = engines_.find(key);
  if (it == engines_.end())
    it = engines_.emplace(key, std::make_unique<pipeline::FeatureEngine>(rig, cfg_)).first;
  return *it->second;
}

size_t EngineCache::size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return engines_.size();
}

std::vector<int> select_frames(const std::vector<RigFrame>& frames, double start, double end,
                               double rate) {
  std::vector<int> out;
  const double period = rate > 0 ? 1.0 / rate : 0.0;
  double next = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < frames.size(); ++i) {
    const double t = frames[i].time;
    if (t < start || t > end) continue;
    if (t + 1e-3 * period < next) continue;
    out.push_back(static_cast<int>(i));
    next = t + period;
  }
  return out;
}

std::vector<std::vector<MethodFrame>> compute_method_frames(
    const std::vector<const FeatureMethod*>& methods, const std::vector<RigFrame>& frames,
    const std::vector<int>& pick, const RigConfig& rig, const pipeline::FeatureEngine* engine,
    int threads) {
  bool need_ibs = false;
  for (const auto* m : methods) need_ibs = need_ibs || m->uses_ibs();
  if (need_ibs && !engine) throw BisectorError("an IBS method needs a feature engine");
  std::vector<std::vector<MethodFrame>> out(methods.size(), std::vector<MethodFrame>(pick.size()));
  parallel_for(pick.size(), threads, [&](size_t i) {
    const RigFrame& f = frames[pick[i]];
    pipeline::FrameFeature ibs;
    if (need_ibs) ibs = engine->compute(f);
    for (size_t m = 0; m < methods.size(); ++m)
      out[m][i] = methods[m]->compute(f, rig, methods[m]->uses_ibs() ? &ibs : nullptr);
  });
  return out;
}

ClipKeyframes clip_keyframes(const FeatureMethod& method, const std::vector<MethodFrame>& mf,
                             const std::vector<RigFrame>& frames, const std::vector<int>& pick,
                             int64_t frame_begin) {
  ClipKeyframes k;
  k.method = method.name();
  k.method_version = method.version();
  k.method_params = method.params();
  const KeyframeResult r = select_method_keyframes(method, mf);
  k.frames = static_cast<int>(mf.size());
  k.skipped_invalid = r.skipped_invalid;
  for (int i : r.indices) {
    k.indices.push_back(static_cast<int>(pick[i] - frame_begin));
    k.times.push_back(frames[pick[i]].time);
    k.blobs.push_back(method.encode(mf[i]));
  }
  return k;
}

Result<Sequence> sequence_of(const FeatureMethod& method, const ClipRecord& clip) {
  for (const auto& k : clip.keyframes) {
    if (k.method != method.name()) continue;
    if (k.method_version != method.version())
      return Error{"clip " + std::to_string(clip.id) + " was indexed with " + k.method +
                       " version " + std::to_string(k.method_version) + ", this program has " +
                       std::to_string(method.version()) + ": re-index",
                   clip.session_path,
                   {},
                   {}};
    std::vector<std::vector<float>> frames;
    for (const auto& b : k.blobs) {
      auto f = method.decode(b.data(), b.size());
      if (!f.ok())
        return Error{"clip " + std::to_string(clip.id) + ": " + f.error().to_string(),
                     clip.session_path,
                     {},
                     {}};
      if (f->valid) frames.push_back(std::move(f->flat));
    }
    Sequence s = Sequence::from(frames);
    s.dim = method.dim();
    return s;
  }
  return Error{"clip " + std::to_string(clip.id) + " has no key-frames of method " + method.name(),
               clip.session_path,
               {},
               {}};
}

Result<LoadedSession> load_session(const std::string& path, const PipelineConfig& cfg) {
  auto r = replay::read_session(path);
  if (!r.ok()) return r.error();
  LoadedSession s{std::move(r.value()), {}};
  s.frames = pipeline::assemble_frames(s.read.session.samples, s.read.session.rig, cfg.live);
  return s;
}

namespace {
std::vector<std::unique_ptr<FeatureMethod>> make_methods(const IndexOptions& opts) {
  std::vector<std::unique_ptr<FeatureMethod>> ms;
  for (const auto& n : opts.methods) ms.push_back(make_method(n, opts.config));
  return ms;
}
double effective_rate(const IndexOptions& opts) {
  return opts.rate < 0 ? opts.config.live.feature_rate : opts.rate;
}
constexpr const char* kRateKey = meta_key::kIndexRate;
}  // namespace

Result<std::optional<double>> indexed_rate(Database& db) {
  auto v = db.meta(kRateKey);
  if (!v.ok()) return v.error();
  if (!v->has_value()) return std::optional<double>{};
  const std::string& text = **v;
  double d = 0.0;
  const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), d);
  if (ec != std::errc() || p != text.data() + text.size() || !(d >= 0.0))
    return Error{"meta " + std::string(kRateKey) + "='" + text + "' is not a rate", db.path(), {}, {}};
  return std::optional<double>{d};
}

Result<Sequence> query_sequence(const LoadedSession& s, int segment, const FeatureMethod& method,
                                EngineCache& engines, const IndexOptions& opts) {
  const auto& anns = s.read.session.annotations;
  double start = -std::numeric_limits<double>::infinity(), end = -start;
  if (segment >= 0) {
    if (segment >= static_cast<int>(anns.size()))
      return Error{"segment " + std::to_string(segment) + " does not exist (the session has " +
                       std::to_string(anns.size()) + " labelled segments)",
                   s.read.path,
                   {},
                   {}};
    start = anns[segment].start, end = anns[segment].end;
  }
  const auto pick = select_frames(s.frames, start, end, effective_rate(opts));
  const pipeline::FeatureEngine* engine =
      method.uses_ibs() ? &engines.get(s.read.session.rig) : nullptr;
  const auto mf =
      compute_method_frames({&method}, s.frames, pick, s.read.session.rig, engine, opts.threads);
  const auto r = select_method_keyframes(method, mf[0]);
  std::vector<std::vector<float>> frames;
  for (int i : r.indices) frames.push_back(mf[0][i].flat);
  if (frames.empty())
    return Error{
        "no frame of the query has a valid " + method.name() + " feature", s.read.path, {}, {}};
  return Sequence::from(frames);
}

IndexReport index_sessions(Database& db, const std::vector<std::string>& files,
                           const IndexOptions& opts,
                           const std::function<void(const IndexProgress&)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  IndexReport rep;
  rep.sessions = static_cast<int>(files.size());
  {
    const double rate = effective_rate(opts);
    auto stored = indexed_rate(db);
    if (!stored.ok()) throw BisectorError(stored.error());
    if (!stored->has_value()) {
      if (auto st = db.set_meta(kRateKey, fmt::format("{}", rate)); !st.ok())
        throw BisectorError(st.error());
    } else if (std::fabs(**stored - rate) > 1e-9 * std::max(1.0, rate)) {
      throw BisectorError(Error{fmt::format("the database was indexed at {} frames/s; indexing at {} "
                                            "would mix rates (use --rate {}, or another database)",
                                            **stored, rate, **stored),
                                db.path(), {}, {}});
    }
  }
  const auto methods = make_methods(opts);
  std::vector<const FeatureMethod*> mptr;
  for (const auto& m : methods) mptr.push_back(m.get());
  EngineCache engines(opts.config);
  IndexProgress prog;
  prog.sessions_total = rep.sessions;
  auto report = [&](const std::string& path, const std::string& status) {
    ++prog.sessions_done;
    prog.path = path, prog.status = status, prog.clips = rep.clips;
    if (progress) progress(prog);
  };
  auto fail = [&](const std::string& path, const std::string& hash, const std::string& why) {
    ++rep.failed;
    rep.problems.push_back(path + ": " + why);
    if (!hash.empty()) {
      if (auto st = db.record_failed_session(hash, path, why); !st.ok())
        rep.problems.push_back(path + ": could not record the failure: " + st.error().to_string());
    }
    report(path, "failed: " + why);
  };
  for (const auto& path : files) {
    auto hash = file_content_hash(path);
    if (!hash.ok()) {
      fail(path, "", hash.error().to_string());
      continue;
    }
    if (!opts.reindex) {
      auto known = db.session(*hash);
      if (known.ok() && known->has_value() && (*known)->status == "indexed") {
        ++rep.skipped;
        report(path, "skipped (already indexed)");
        continue;
      }
    }
    auto loaded = load_session(path, opts.config);
    if (!loaded.ok()) {
      fail(path, *hash, loaded.error().to_string());
      continue;
    }
    const auto& sess = loaded->read.session;
    std::string note;
    if (loaded->read.damage)
      note = "damaged at byte " + std::to_string(loaded->read.damage->offset) + " (" +
             loaded->read.damage->reason + "); indexed what was salvaged";
    try {
      const pipeline::FeatureEngine* engine = nullptr;
      for (const auto* m : mptr)
        if (m->uses_ibs()) engine = &engines.get(sess.rig);
      std::vector<ClipRecord> clips;
      for (size_t a = 0; a < sess.annotations.size(); ++a) {
        const auto& ann = sess.annotations[a];
        const auto pick = select_frames(loaded->frames, ann.start, ann.end, effective_rate(opts));
        if (pick.empty()) {
          rep.problems.push_back(path + ": segment " + std::to_string(a) + " (" + ann.label +
                                 ") has no frames; not indexed");
          continue;
        }
        const auto mf =
            compute_method_frames(mptr, loaded->frames, pick, sess.rig, engine, opts.threads);
        rep.frames += pick.size();
        ClipRecord c;
        c.label = ann.label;
        c.object = !ann.object.empty()
                       ? ann.object
                       : (sess.rig.object ? sess.rig.object->name : sess.metadata.object);
        c.session_path = path, c.session_hash = *hash, c.segment = static_cast<int>(a);
        c.frame_begin = pick.front(), c.frame_end = pick.back() + 1;
        c.start = ann.start, c.end = ann.end;
        for (size_t m = 0; m < mptr.size(); ++m)
          c.keyframes.push_back(
              clip_keyframes(*mptr[m], mf[m], loaded->frames, pick, c.frame_begin));
        clips.push_back(std::move(c));
      }
      auto ids = db.add_session(SessionRecord{*hash, path, "indexed", note, 0}, clips);
      if (!ids.ok()) {
        fail(path, "", ids.error().to_string());
        continue;
      }
      if (!note.empty()) rep.problems.push_back(path + ": " + note);
      ++rep.indexed;
      rep.clips += static_cast<int>(clips.size());
      report(path, "indexed, " + std::to_string(clips.size()) + " clips");
    } catch (const std::exception& e) {
      fail(path, *hash, e.what());
    }
  }
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace bisector::recognizer
