// Retrieval over databases of 185, 10,000, 100,000 and 1,000,000 clips: k-NN (k = 10) by
// brute force (a full DTW per clip: the same-run baseline) against the pruned cascade and the
// cascade behind the coarse index (same answer: checked here on every query brute force ran,
// and the run fails if one differs), with the speed-up and the fraction of full DTW
// evaluations as ratios; the memory the 1M-clip store holds; index throughput in clips/s/core
// as a multiple of real time; database size per clip.
//
// Clips: the multi_pfh key-frames of an indexed database when BISECTOR_BENCH_DB names one
// (e.g. the 185 synthetic clips), else 185 generated clips (20 prototype motions with noise);
// the larger sets are grown from those by perturbing every key-frame feature (V^r and the PFH
// each scaled by log-normal noise and renormalised, a key-frame dropped or repeated at random).
// Every clip is held in one ClipStore (contiguous floats). Brute force at 1M runs 3 queries.
#include <benchmark/benchmark.h>
#include <bisector/pipeline/feature.h>
#include <bisector/pipeline/frame_assembly.h>
#include <bisector/recognizer/database.h>
#include <bisector/recognizer/indexer.h>
#include <bisector/recognizer/retrieval.h>
#include <bisector/synth/generator.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <random>
#include <thread>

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

template <typename Rng>
pipeline::FrameFeature perturb(const pipeline::FrameFeature& f, Rng& rng, double sigma) {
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
  static const RigFrame frame;
  static const RigConfig rig;
  for (const auto& f : kf) fl.push_back(method().compute(frame, rig, &f).flat);
  return Sequence::from(fl);
}

template <typename Rng>
std::vector<pipeline::FrameFeature> grown(const std::vector<pipeline::FrameFeature>& b, Rng& rng) {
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

// VmRSS and VmHWM of this process, bytes (0 if /proc is not there).
std::pair<size_t, size_t> resident() {
  std::ifstream f("/proc/self/status");
  std::string key;
  size_t rss = 0, hwm = 0;
  while (f >> key) {
    size_t kb = 0;
    if (key == "VmRSS:" && f >> kb) rss = kb * 1024;
    if (key == "VmHWM:" && f >> kb) hwm = kb * 1024;
  }
  return {rss, hwm};
}

struct Data {
  ClipStore db{method().dim()};
  std::vector<Sequence> queries;
  std::optional<ClipIndex> index;
  double generate_seconds = 0, index_seconds = 0;
  size_t rss_before = 0, rss_store = 0, rss_index = 0, hwm = 0;
};

constexpr int kThreads = 2;  // the machine's cores (shared): generation and the index build

// Clip i (the base clips first, then ones grown from them, each from its own seed so that two
// threads make the same clips as one).
Sequence clip_of(const std::vector<std::vector<pipeline::FrameFeature>>& base, size_t i) {
  if (i < base.size()) return to_sequence(base[i]);
  std::mt19937_64 rng(i * 0x9E3779B97F4A7C15ull ^ 11u);
  return to_sequence(grown(base[i % base.size()], rng));
}

const Data& data(size_t n) {
  static std::map<size_t, Data> cache;
  auto it = cache.find(n);
  if (it != cache.end()) return it->second;
  static const auto base = base_clips();
  Data& d = cache[n];
  d.rss_before = resident().first;
  const auto t0 = std::chrono::steady_clock::now();
  size_t base_frames = 0;
  for (const auto& b : base) base_frames += b.size();
  // Growing keeps a clip's expected length; 1% slack keeps the store from regrowing.
  d.db.reserve(n, static_cast<size_t>(1.01 * base_frames * n / base.size()) + 1000);
  constexpr size_t kChunk = 8192;
  std::vector<Sequence> chunk(kChunk);
  for (size_t from = 0; from < n; from += kChunk) {
    const size_t to = std::min(n, from + kChunk);
    auto work = [&](int t) {
      for (size_t i = from + t; i < to; i += kThreads) chunk[i - from] = clip_of(base, i);
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < kThreads; ++t) pool.emplace_back(work, t);
    work(0);
    for (auto& th : pool) th.join();
    for (size_t i = from; i < to; ++i) d.db.add(chunk[i - from]);
  }
  const auto t1 = std::chrono::steady_clock::now();
  d.rss_store = resident().first;
  ClipIndexOptions io;
  io.threads = kThreads;
  d.index.emplace(method(), d.db, io);
  const auto t2 = std::chrono::steady_clock::now();
  std::tie(d.rss_index, d.hwm) = resident();
  d.generate_seconds = std::chrono::duration<double>(t1 - t0).count();
  d.index_seconds = std::chrono::duration<double>(t2 - t1).count();
  std::mt19937 rng(11);
  for (int q = 0; q < 16; ++q)
    d.queries.push_back(to_sequence(grown(base[(q * 37) % base.size()], rng)));
  return d;
}

enum Mode { kBrute = 0, kCascade = 1, kIndexed = 2 };
const char* const kModeNames[] = {"brute force", "cascade", "cascade + index"};

struct Measured {
  double seconds_per_query = 0;
  double dtw_per_query = 0;
  double index_pruned = 0;  ///< fraction of candidates skipped on the index bound
};
std::map<std::pair<size_t, int>, Measured> g_measured;
// Brute-force answers by (clips, query), and how many pruned answers were compared with them.
std::map<std::pair<size_t, size_t>, std::vector<Neighbor>> g_brute;
std::map<std::pair<size_t, int>, size_t> g_compared;
bool g_differs = false;

bool same(const std::vector<Neighbor>& a, const std::vector<Neighbor>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i].index != b[i].index || a[i].distance != b[i].distance) return false;
  return true;
}

void BM_Query(benchmark::State& state) {
  const size_t n = static_cast<size_t>(state.range(0));
  const Mode mode = static_cast<Mode>(state.range(1));
  const Data& d = data(n);
  SearchStats st;
  size_t q = 0, queries = 0;
  for (auto _ : state) {
    const size_t qi = q++ % d.queries.size();
    const auto& query = d.queries[qi];
    auto r = mode == kBrute     ? knn_brute_force(method(), query, d.db, 10, 0.0, &st)
             : mode == kCascade ? knn_pruned(method(), query, d.db, 10, 0.0, &st)
                                : knn_pruned(method(), query, d.db, 10, 0.0, &st, -1, &*d.index);
    benchmark::DoNotOptimize(r);
    ++queries;
    state.PauseTiming();
    if (mode == kBrute) {
      g_brute[{n, qi}] = std::move(r);
    } else if (auto b = g_brute.find({n, qi}); b != g_brute.end()) {
      ++g_compared[{n, mode}];
      if (!same(b->second, r)) {
        g_differs = true;
        state.SkipWithError(("pruned answer differs from brute force on query " +
                             std::to_string(qi) + " of " + std::to_string(n) + " clips")
                                .c_str());
        break;
      }
    }
    state.ResumeTiming();
  }
  state.counters["dtw_per_query"] = static_cast<double>(st.dtw_started) / queries;
  state.counters["index_skips"] = static_cast<double>(st.pruned_index) / queries;
  state.counters["first_last_skips"] = static_cast<double>(st.pruned_first_last) / queries;
  state.counters["box_skips"] = static_cast<double>(st.pruned_box) / queries;
  state.counters["clips"] = static_cast<double>(n);
  state.SetLabel(kModeNames[mode]);
  auto& m = g_measured[{n, mode}];
  m.dtw_per_query = static_cast<double>(st.dtw_started) / queries;
  m.index_pruned = static_cast<double>(st.pruned_index) / std::max<size_t>(1, st.candidates);
}
// Brute force costs about 8 us per clip: at 100,000 clips each of the 16 queries once, at
// 1,000,000 three of them (and the cascade without the index on the same three).
BENCHMARK(BM_Query)
    ->ArgsProduct({{185, 10000}, {kBrute, kCascade, kIndexed}})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5);
BENCHMARK(BM_Query)->Args({100000, kBrute})->Unit(benchmark::kMillisecond)->Iterations(16);
BENCHMARK(BM_Query)
    ->ArgsProduct({{100000}, {kCascade, kIndexed}})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5);
BENCHMARK(BM_Query)
    ->ArgsProduct({{1000000}, {kBrute, kCascade}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK(BM_Query)->Args({1000000, kIndexed})->Unit(benchmark::kMillisecond)->Iterations(32);

// Index throughput: one synthetic clip generated in memory, then exactly what `bisector
// index --rate 10` does for it (frame assembly, features of all methods at 10 frames/s, the
// rate docs/evaluation.md indexes at, key-frames) on one thread; the same-run baseline is the
// clip's own duration (real time).
double g_index_clips_per_s = 0, g_index_realtime = 0, g_index_rate = 0;
void BM_IndexClip(benchmark::State& state) {
  synth::ClipSpec spec;
  spec.cls = synth::InteractionClass::pick_up;
  spec.object = "box";
  spec.variant = synth::variants_for(spec.object, spec.cls).front();
  const auto session = synth::generate_clip(spec);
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
          for (int f = 0; f < d.db.frames(i); ++f) {
            // The stored form of a key-frame: all levels, the PFH, the IBS summary. Its size
            // does not depend on the values (SQLite stores the blob as it is).
            pipeline::FrameFeature ff;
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
        int mode = 0;
        std::sscanf(name.c_str(), "BM_Query/%zu/%d", &n, &mode);
        g_measured[{n, mode}].seconds_per_query = r.GetAdjustedRealTime() / 1e3;  // ms -> s
      }
      ConsoleReporter::ReportRuns(runs);
    }
  } reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  std::printf("\nclips: %s\n", g_source.c_str());
  bool unchecked = false;
  for (size_t n : {size_t{185}, size_t{10000}, size_t{100000}, size_t{1000000}}) {
    const auto b = g_measured[{n, kBrute}];
    if (b.seconds_per_query <= 0) continue;
    std::printf("%7zu clips: brute force %.1f ms per query, %.0f full DTWs\n", n,
                b.seconds_per_query * 1e3, b.dtw_per_query);
    for (int mode : {kCascade, kIndexed}) {
      const auto p = g_measured[{n, mode}];
      if (p.seconds_per_query <= 0) continue;
      const size_t compared = g_compared[{n, mode}];
      unchecked |= compared == 0;
      std::printf(
          "               %-15s %.2f ms per query (%.1fx faster), %.0f full DTWs (%.1fx "
          "fewer), %.1f%% of clips skipped on the index bound; the answer identical to brute "
          "force's in %zu of %zu comparisons\n",
          kModeNames[mode], p.seconds_per_query * 1e3, b.seconds_per_query / p.seconds_per_query,
          p.dtw_per_query, b.dtw_per_query / std::max(1.0, p.dtw_per_query), 100.0 * p.index_pruned,
          g_differs ? size_t{0} : compared, compared);
    }
  }
  for (size_t n : {size_t{100000}, size_t{1000000}}) {
    if (g_measured[{n, kIndexed}].seconds_per_query <= 0) continue;
    const Data& d = data(n);
    std::printf(
        "%7zu clips in memory: store %.1f MB (%.0f bytes per clip, %.2f key-frames per clip), "
        "index %.1f MB, resident %.1f MB -> %.1f MB with the store -> %.1f MB with the index "
        "(peak %.1f MB); made in %.1f s, index built in %.1f s (%d threads)\n",
        n, d.db.bytes() / 1e6, static_cast<double>(d.db.bytes()) / n,
        static_cast<double>(d.db.total_frames()) / n, d.index->bytes() / 1e6, d.rss_before / 1e6,
        d.rss_store / 1e6, d.rss_index / 1e6, d.hwm / 1e6, d.generate_seconds, d.index_seconds,
        kThreads);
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
  if (g_differs) {
    std::fprintf(stderr, "FAILED: a pruned answer differs from brute force (above)\n");
    return 1;
  }
  if (unchecked) {
    std::fprintf(stderr, "FAILED: a pruned run was not compared with brute force\n");
    return 1;
  }
  return 0;
}
