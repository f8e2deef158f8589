// Retrieval over databases of 185, 10,000 and 100,000 clips: k-NN (k = 10) by brute force
// (a full DTW per clip: the same-run baseline) against the pruned cascade (same answer),
// with the speed-up and the fraction of full DTW evaluations as ratios; index throughput in
// clips/s/core as a multiple of real time; database size per clip.
//
// Clips: the multi_pfh key-frames of an indexed database when BISECTOR_BENCH_DB names one
// (e.g. the 185 synthetic clips), else 185 generated clips (20 prototype motions with noise);
// the larger sets are grown from those by perturbing every key-frame feature (V^r and the PFH
// each scaled by log-normal noise and renormalised, a key-frame dropped or repeated at random).
#include <benchmark/benchmark.h>
#include <bisector/pipeline/feature.h>
#include <bisector/pipeline/frame_assembly.h>
#include <bisector/recognizer/database.h>
#include <bisector/recognizer/indexer.h>
#include <bisector/recognizer/retrieval.h>
#include <bisector/replay/synth.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>

using namespace bisector;
using namespace bisector::recognizer;

namespace {

const PipelineConfig& cfg() {
  static const PipelineConfig c;
  return c;
}
const FeatureMethod& method() {
  static const auto m = make_method("multi_pfh", cfg());
  return *m;
}

pipeline::FrameFeature normalised(pipeline::FrameFeature f) {
  for (auto& v : f.V) {
    double s = 0;
    for (float x : v) s += x;
    if (s > 0)
      for (auto& x : v) x = static_cast<float>(x / s);
  }
  double s = 0;
  for (float x : f.pfh) s += x;
  if (s > 0)
    for (auto& x : f.pfh) x = static_cast<float>(x / s);
  return f;
}

pipeline::FrameFeature perturb(const pipeline::FrameFeature& f, std::mt19937& rng, double sigma) {
  std::normal_distribution<double> g(0.0, sigma);
  pipeline::FrameFeature o = f;
  for (auto& v : o.V)
    for (auto& x : v) x = static_cast<float>(x * std::exp(g(rng)) + 1e-4 * std::fabs(g(rng)));
  for (auto& x : o.pfh) x = static_cast<float>(x * std::exp(g(rng)) + 1e-4 * std::fabs(g(rng)));
  return normalised(o);
}

std::string g_source;

// The base clips as FrameFeature key-frame lists.
std::vector<std::vector<pipeline::FrameFeature>> base_clips() {
  std::vector<std::vector<pipeline::FrameFeature>> out;
  if (const char* p = std::getenv("BISECTOR_BENCH_DB"); p && std::filesystem::exists(p)) {
    auto db = Database::open(p);
    if (db.ok()) {
      auto clips = db->clips_for_method("multi_pfh");
      if (clips.ok())
        for (auto& c : *clips)
          if (!c.keyframes.empty()) out.push_back(c.keyframes);
    }
    if (!out.empty()) {
      g_source = std::to_string(out.size()) + " indexed clips of " + p;
      return out;
    }
  }
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::vector<pipeline::FrameFeature>> protos;
  for (int p = 0; p < 20; ++p) {
    std::vector<pipeline::FrameFeature> seq;
    const int n = 3 + p % 6;
    for (int k = 0; k < n; ++k) {
      pipeline::FrameFeature f;
      f.valid = true;
      for (int r = 0; r < pipeline::kLevelCount; ++r) {
        f.V[r].resize(pipeline::kLevelSizes[r]);
        for (auto& x : f.V[r]) x = static_cast<float>(std::pow(u(rng), 4));
      }
      for (auto& x : f.pfh) x = static_cast<float>(std::pow(u(rng), 3));
      seq.push_back(normalised(f));
    }
    protos.push_back(seq);
  }
  for (int i = 0; i < 185; ++i) {
    std::vector<pipeline::FrameFeature> seq;
    for (const auto& f : protos[i % 20]) seq.push_back(perturb(f, rng, 0.3));
    out.push_back(seq);
  }
  g_source = "185 generated clips (20 prototypes; BISECTOR_BENCH_DB not set or unreadable)";
  return out;
}

Sequence to_sequence(const std::vector<pipeline::FrameFeature>& kf) {
  std::vector<std::vector<float>> fl;
  for (const auto& f : kf) fl.push_back(method().compute(RigFrame{}, RigConfig{}, &f).flat);
  return Sequence::from(fl);
}

std::vector<pipeline::FrameFeature> grown(const std::vector<pipeline::FrameFeature>& b,
                                          std::mt19937& rng) {
  std::vector<pipeline::FrameFeature> s;
  std::uniform_int_distribution<int> pick(0, 9);
  for (const auto& f : b) {
    const int r = pick(rng);
    if (r == 0 && b.size() > 2) continue;  // drop this key-frame
    s.push_back(perturb(f, rng, 0.15));
    if (r == 1) s.push_back(perturb(f, rng, 0.15));  // or repeat it
  }
  return s;
}

struct Data {
  std::vector<Sequence> db;
  std::vector<Sequence> queries;
};

const Data& data(size_t n) {
  static std::map<size_t, Data> cache;
  auto it = cache.find(n);
  if (it != cache.end()) return it->second;
  static const auto base = base_clips();
  std::mt19937 rng(11);
  Data d;
  for (size_t i = 0; i < n; ++i)
    d.db.push_back(i < base.size() ? to_sequence(base[i])
                                   : to_sequence(grown(base[i % base.size()], rng)));
  for (int q = 0; q < 16; ++q)
    d.queries.push_back(to_sequence(grown(base[(q * 37) % base.size()], rng)));
  return cache.emplace(n, std::move(d)).first->second;
}

struct Measured {
  double seconds_per_query = 0;
  double dtw_per_query = 0;
};
std::map<std::pair<size_t, bool>, Measured> g_measured;

void BM_Query(benchmark::State& state) {
  const size_t n = static_cast<size_t>(state.range(0));
  const bool pruned = state.range(1) != 0;
  const Data& d = data(n);
  SearchStats st;
  size_t q = 0, queries = 0;
  for (auto _ : state) {
    const auto& query = d.queries[q++ % d.queries.size()];
    auto r = pruned ? knn_pruned(method(), query, d.db, 10, 0.0, &st)
                    : knn_brute_force(method(), query, d.db, 10, 0.0, &st);
    benchmark::DoNotOptimize(r);
    ++queries;
  }
  state.counters["dtw_per_query"] = static_cast<double>(st.dtw_started) / queries;
  state.counters["clips"] = static_cast<double>(n);
  state.SetLabel(pruned ? "pruned" : "brute force");
  auto& m = g_measured[{n, pruned}];
  m.dtw_per_query = static_cast<double>(st.dtw_started) / queries;
}
BENCHMARK(BM_Query)
    ->ArgsProduct({{185, 10000, 100000}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5);

// Index throughput: one synthetic clip generated in memory, then exactly what `bisector
// index --rate 10` does for it (frame assembly, features of all methods at 10 frames/s, the
// rate docs/evaluation.md indexes at, key-frames) on one thread; the same-run baseline is the
// clip's own duration (real time).
double g_index_clips_per_s = 0, g_index_realtime = 0, g_index_rate = 0;
void BM_IndexClip(benchmark::State& state) {
  replay::synth::ClipSpec spec;
  spec.cls = replay::synth::InteractionClass::pick_up;
  spec.object = "box";
  spec.variant = replay::synth::variants_for(spec.object, spec.cls).front();
  const auto session = replay::synth::generate_clip(spec);
  const double rate = 10.0;
  g_index_rate = rate;
  EngineCache engines(cfg());
  std::vector<std::unique_ptr<FeatureMethod>> ms;
  std::vector<const FeatureMethod*> mp;
  for (const auto& name : method_names())
    ms.push_back(make_method(name, cfg())), mp.push_back(ms.back().get());
  const auto& engine = engines.get(session.rig);
  double seconds = 0, clip_seconds = 0;
  int clips = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto frames = pipeline::assemble_frames(session.samples, session.rig, cfg().live);
    for (const auto& a : session.annotations) {
      const auto pick = select_frames(frames, a.start, a.end, rate);
      const auto mf = compute_method_frames(mp, frames, pick, session.rig, &engine, 1);
      for (size_t m = 0; m < mp.size(); ++m)
        benchmark::DoNotOptimize(clip_keyframes(*mp[m], mf[m], frames, pick, pick.front()));
      clip_seconds += a.end - a.start;
      ++clips;
    }
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  g_index_clips_per_s = clips / seconds;
  g_index_realtime = clip_seconds / seconds;
  state.counters["clips_per_s_per_core"] = g_index_clips_per_s;
  state.counters["x_real_time"] = g_index_realtime;
}
BENCHMARK(BM_IndexClip)->Unit(benchmark::kSecond)->Iterations(1);

std::string c_hash(size_t s) { return "hash" + std::to_string(s); }

// Database size per clip: 10,000 clips (multi_pfh key-frames) written in sessions of 50.
double g_bytes_per_clip = 0, g_keyframes_per_clip = 0;
void BM_DatabaseSize(benchmark::State& state) {
  const Data& d = data(10000);
  const std::string path = (std::filesystem::temp_directory_path() / "bench_retrieval.db").string();
  for (auto _ : state) {
    for (const char* ext : {"", "-wal", "-shm"}) std::filesystem::remove(path + ext);
    {
      auto db = Database::open(path);
      if (!db.ok()) {
        state.SkipWithError(db.error().to_string().c_str());
        return;
      }
      size_t kf = 0;
      for (size_t s = 0; s < d.db.size() / 50; ++s) {
        std::vector<ClipRecord> clips;
        for (size_t i = s * 50; i < (s + 1) * 50; ++i) {
          ClipRecord c;
          c.label = "hold", c.object = "box", c.session_path = "s" + std::to_string(s);
          c.session_hash = c.session_path, c.segment = static_cast<int>(i);
          ClipKeyframes k;
          k.method = "multi_pfh", k.method_version = 1, k.method_params = method().params();
          for (int f = 0; f < d.db[i].frames; ++f) {
            pipeline::FrameFeature ff;  // rebuild the stored form: all levels + PFH
            ff.valid = true;
            for (int r = 0; r < pipeline::kLevelCount; ++r)
              ff.V[r].assign(pipeline::kLevelSizes[r], 0.01f);
            k.blobs.push_back(encode_frame_feature(ff));
            k.indices.push_back(f), k.times.push_back(f * 0.1);
          }
          kf += k.blobs.size();
          c.keyframes.push_back(std::move(k));
          clips.push_back(std::move(c));
        }
        auto r = db->add_session({c_hash(s), "s", "indexed", "", 0}, clips);
        if (!r.ok()) {
          state.SkipWithError(r.error().to_string().c_str());
          return;
        }
      }
      g_keyframes_per_clip = static_cast<double>(kf) / d.db.size();
    }
    uintmax_t bytes = 0;
    for (const char* ext : {"", "-wal"})
      if (std::filesystem::exists(path + ext)) bytes += std::filesystem::file_size(path + ext);
    g_bytes_per_clip = static_cast<double>(bytes) / d.db.size();
  }
  state.counters["bytes_per_clip"] = g_bytes_per_clip;
  for (const char* ext : {"", "-wal", "-shm"}) std::filesystem::remove(path + ext);
}
BENCHMARK(BM_DatabaseSize)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  // Collect per-benchmark real time per iteration for the summary.
  class Reporter : public benchmark::ConsoleReporter {
   public:
    void ReportRuns(const std::vector<Run>& runs) override {
      for (const auto& r : runs) {
        const std::string name = r.benchmark_name();
        if (name.rfind("BM_Query/", 0) != 0) continue;
        size_t n = 0;
        int pr = 0;
        std::sscanf(name.c_str(), "BM_Query/%zu/%d", &n, &pr);
        g_measured[{n, pr != 0}].seconds_per_query = r.GetAdjustedRealTime() / 1e3;  // ms -> s
      }
      ConsoleReporter::ReportRuns(runs);
    }
  } reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  std::printf("\nclips: %s\n", g_source.c_str());
  for (size_t n : {size_t{185}, size_t{10000}, size_t{100000}}) {
    const auto b = g_measured[{n, false}], p = g_measured[{n, true}];
    if (b.seconds_per_query <= 0 || p.seconds_per_query <= 0) continue;
    std::printf(
        "%6zu clips: brute force %.2f ms, pruned %.2f ms per query (%.1fx faster); "
        "full DTWs %.0f -> %.0f per query (%.1fx fewer)\n",
        n, b.seconds_per_query * 1e3, p.seconds_per_query * 1e3,
        b.seconds_per_query / p.seconds_per_query, b.dtw_per_query, p.dtw_per_query,
        b.dtw_per_query / std::max(1.0, p.dtw_per_query));
  }
  if (g_index_clips_per_s > 0)
    std::printf(
        "index throughput: %.3f clips/s/core (all 7 methods, features at %.0f Hz) = %.3fx "
        "real time per core\n",
        g_index_clips_per_s, g_index_rate, g_index_realtime);
  if (g_bytes_per_clip > 0)
    std::printf("database size: %.0f bytes per clip (multi_pfh only, %.1f key-frames per clip)\n",
                g_bytes_per_clip, g_keyframes_per_clip);
  benchmark::Shutdown();
  return 0;
}
