// The feature engine at the default density: time per stage, and the ratios that matter for
// running live — (a) a whole frame against qhull's Delaunay alone on the same sites (goal
// <= 1.3), (b) full against culled input (goal >= 3x), frames per second per core (goal >= 30)
// — plus peak heap memory per frame and the observed ranges of d_multi and d_PFH.
// Frames: the synthetic dataset's clips (synth/generator.h), else CMU BVH with a scripted box.
#include <bisector/pipeline/feature.h>
#include <bisector/pipeline/ibs.h>
#include <bisector/pipeline/pfh.h>
#include <bisector/synth/generator.h>
#include <bisector/synth/objects.h>

#include "../tests/pipeline/feature_test_support.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <malloc.h>
#include <vector>

// Heap accounting by interposing malloc (qhull allocates with malloc, C++ with new, which
// ends in malloc), for "peak memory per frame". Not under ASan, which owns malloc itself.
#if defined(__SANITIZE_ADDRESS__)
#define BISECTOR_COUNT_HEAP 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define BISECTOR_COUNT_HEAP 0
#endif
#endif
#ifndef BISECTOR_COUNT_HEAP
#define BISECTOR_COUNT_HEAP 1
#endif

namespace {
std::atomic<long> g_heap{0}, g_peak{0};
void heap_add(long n) {
  const long now = g_heap.fetch_add(n, std::memory_order_relaxed) + n;
  long p = g_peak.load(std::memory_order_relaxed);
  while (now > p && !g_peak.compare_exchange_weak(p, now, std::memory_order_relaxed)) {
  }
}
}  // namespace

#if BISECTOR_COUNT_HEAP
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void __libc_free(void*);
void* __libc_memalign(size_t, size_t);
void* malloc(size_t n) {
  void* p = __libc_malloc(n);
  if (p) heap_add(static_cast<long>(malloc_usable_size(p)));
  return p;
}
void* calloc(size_t a, size_t b) {
  void* p = __libc_calloc(a, b);
  if (p) heap_add(static_cast<long>(malloc_usable_size(p)));
  return p;
}
void* realloc(void* q, size_t n) {
  const long before = q ? static_cast<long>(malloc_usable_size(q)) : 0;
  void* p = __libc_realloc(q, n);
  if (p) heap_add(static_cast<long>(malloc_usable_size(p)) - before);
  else if (n == 0) heap_add(-before);
  return p;
}
void free(void* p) {
  if (p) heap_add(-static_cast<long>(malloc_usable_size(p)));
  __libc_free(p);
}
void* memalign(size_t a, size_t n) {
  void* p = __libc_memalign(a, n);
  if (p) heap_add(static_cast<long>(malloc_usable_size(p)));
  return p;
}
void* aligned_alloc(size_t a, size_t n) { return memalign(a, n); }
int posix_memalign(void** out, size_t a, size_t n) {
  *out = memalign(a, n);
  return *out ? 0 : 12;
}
}
#endif

using namespace bisector;
using namespace bisector::pipeline;

namespace {

struct Set {
  std::string name;
  RigConfig rig;
  std::vector<RigFrame> frames;
  std::unique_ptr<FeatureEngine> culled, full;
  std::unique_ptr<FeatureEngine> near_shell;  // the culled engine with the shell before issue 13
};

// The shell radius before issue 13 (0.5 of the scene's diagonal; it cut floor contacts): the
// far shell's cost is measured against it in the same run.
constexpr double kNearShellFactor = 0.5;

struct Data {
  std::string source;
  std::vector<Set> sets;
  size_t frames() const {
    size_t n = 0;
    for (const auto& s : sets) n += s.frames.size();
    return n;
  }
};

// The culled engine's config: the defaults, or ibs.cull_weight from BISECTOR_BENCH_CULL_WEIGHT
// (to measure what a looser cut would buy; the summary reports what it costs in accuracy).
PipelineConfig bench_culled_config() {
  PipelineConfig c;
  if (const char* w = std::getenv("BISECTOR_BENCH_CULL_WEIGHT")) c.ibs.cull_weight = std::atof(w);
  return c;
}

// A few clips of the synthetic dataset, different objects and classes, 8 frames each.
bool synthetic_sets(Data& d) {
  std::vector<synth::ClipSpec> specs;
  try {
    specs = synth::default_dataset_specs(1, 185, 60.0);
  } catch (const std::exception&) {
    return false;
  }
  if (specs.empty()) return false;
  const std::string mesh_dir =
      (std::filesystem::temp_directory_path() / "bisector-bench-objects").string();
  std::filesystem::create_directories(mesh_dir);
  synth::write_object_meshes(mesh_dir);
  PipelineConfig culled_cfg = bench_culled_config(), full_cfg;
  full_cfg.ibs.cull = false;
  for (size_t k = 0; k < specs.size() && d.sets.size() < 6; k += specs.size() / 6) {
    const synth::SynthClip clip = synth::simulate_clip(specs[k]);
    Set s;
    s.name = specs[k].id + " (" + specs[k].object + ", " +
             std::string(synth::class_label(specs[k].cls)) + ")";
    s.rig = clip.session.rig;
    s.rig.base_dir = mesh_dir;
    const size_t n = clip.truth.size();
    for (int i = 0; i < 8 && n > 0; ++i) {
      const auto& t = clip.truth[(n - 1) * i / 7];
      RigFrame f;
      f.time = t.time;
      f.frame_no = static_cast<uint64_t>((n - 1) * i / 7);
      f.bones = t.bones;
      f.bone_valid.fill(true);
      f.object = t.object;
      f.object_valid = true;
      s.frames.push_back(f);
    }
    auto object = ObjectModel::from_rig(s.rig, culled_cfg.sampling);
    if (!object) return false;
    auto shared = std::make_shared<const ObjectModel>(std::move(object).value());
    s.culled = std::make_unique<FeatureEngine>(s.rig, culled_cfg, shared);
    s.full = std::make_unique<FeatureEngine>(s.rig, full_cfg, shared);
    PipelineConfig near_cfg = culled_cfg;
    near_cfg.ibs.shell_radius_factor = kNearShellFactor;
    s.near_shell = std::make_unique<FeatureEngine>(s.rig, near_cfg, shared);
    d.sets.push_back(std::move(s));
  }
  d.source = "synthetic dataset (bisector::synth), " + std::to_string(d.sets.size()) + " clips";
  return !d.sets.empty();
}

bool cmu_sets(Data& d) {
  PipelineConfig culled_cfg = bench_culled_config(), full_cfg;
  full_cfg.ibs.cull = false;
  for (const char* name : {"115_02.bvh", "141_09.bvh", "143_18.bvh"}) {
    auto real = test::cmu_frames(name, 12);
    if (!real) continue;
    Set s;
    s.name = name;
    s.rig = real->rig;
    s.frames = real->frames;
    auto obj = test::box_object({0.2, 0.15, 0.15}, culled_cfg.sampling.object_samples);
    s.culled = std::make_unique<FeatureEngine>(s.rig, culled_cfg, obj);
    s.full = std::make_unique<FeatureEngine>(s.rig, full_cfg, obj);
    PipelineConfig near_cfg = culled_cfg;
    near_cfg.ibs.shell_radius_factor = kNearShellFactor;
    s.near_shell = std::make_unique<FeatureEngine>(s.rig, near_cfg, obj);
    d.sets.push_back(std::move(s));
  }
  d.source = "CMU BVH with a scripted box";
  return !d.sets.empty();
}

Data& data() {
  static Data d = [] {
    Data x;
    const char* force = std::getenv("BISECTOR_BENCH_CMU");
    if (!(force && *force) && synthetic_sets(x)) return x;
    x.sets.clear();
    cmu_sets(x);
    return x;
  }();
  return d;
}

template <class F>
void over_frames(benchmark::State& state, F&& f) {
  Data& d = data();
  if (d.sets.empty()) {
    state.SkipWithError("no frames: neither the synthetic generator nor CMU data");
    return;
  }
  size_t si = 0, fi = 0;
  for (auto _ : state) {
    f(d.sets[si], d.sets[si].frames[fi]);
    if (++fi == d.sets[si].frames.size()) {
      fi = 0;
      si = (si + 1) % d.sets.size();
    }
  }
}

void BM_FrameCulled(benchmark::State& state) {
  FeatureTimings sum, t;
  long n = 0;
  over_frames(state, [&](Set& s, const RigFrame& f) {
    benchmark::DoNotOptimize(s.culled->compute(f, &t));
    sum.transform += t.transform;
    sum.cull += t.cull;
    sum.qhull += t.qhull;
    sum.ridge_walk += t.ridge_walk;
    sum.weights += t.weights;
    sum.pfh += t.pfh;
    ++n;
  });
  if (n == 0) return;
  const double ms = 1e3 / n;
  state.counters["transform_ms"] = sum.transform * ms;
  state.counters["cull_ms"] = sum.cull * ms;
  state.counters["qhull_ms"] = sum.qhull * ms;
  state.counters["walk_ms"] = sum.ridge_walk * ms;
  state.counters["weights_ms"] = sum.weights * ms;
  state.counters["pfh_ms"] = sum.pfh * ms;
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FrameCulled)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_FrameFull(benchmark::State& state) {
  over_frames(state, [&](Set& s, const RigFrame& f) { benchmark::DoNotOptimize(s.full->compute(f)); });
}
BENCHMARK(BM_FrameFull)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The PFH of 1000 points drawn on a frame's IBS, on each instruction set the CPU has.
void BM_PfhHistogram(benchmark::State& state) {
  Data& d = data();
  if (d.sets.empty()) {
    state.SkipWithError("no frames");
    return;
  }
  const FrameIbs a = d.sets[0].culled->analyse(d.sets[0].frames[d.sets[0].frames.size() / 2]);
  const OrientedPoints pts = sample_ibs(a.ibs, a.weights, 1000, 1);
  const PfhIsa isa = static_cast<PfhIsa>(state.range(0));
  std::array<float, 125> h{};
  if (!pfh_histogram_with(pts, isa, h)) {
    state.SkipWithError("the CPU lacks this instruction set");
    return;
  }
  for (auto _ : state) {
    pfh_histogram_with(pts, isa, h);
    benchmark::DoNotOptimize(h);
  }
  state.SetLabel(isa == PfhIsa::sse2 ? "sse2" : isa == PfhIsa::avx2 ? "avx2" : "avx512");
}
BENCHMARK(BM_PfhHistogram)
    ->Arg(static_cast<int>(PfhIsa::sse2))
    ->Arg(static_cast<int>(PfhIsa::avx2))
    ->Arg(static_cast<int>(PfhIsa::avx512))
    ->Unit(benchmark::kMillisecond);

// CPU time of the calling thread: "per core", and not inflated when other processes share
// the machine (wall time is reported beside it).
double cpu_now() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct Spread {
  double min = 0, median = 0, max = 0;
};
Spread spread(std::vector<double> v) {
  if (v.empty()) return {};
  std::sort(v.begin(), v.end());
  return {v.front(), v[v.size() / 2], v.back()};
}

// The summary the goals are judged on: same frames, same process, one thread.
void summary() {
  Data& d = data();
  if (d.sets.empty()) {
    std::printf("bench_feature: no frames (no synthetic generator, no CMU data): nothing measured\n");
    return;
  }
  const int reps = 3;
  double cpu_culled = 0, cpu_full = 0, cpu_delaunay = 0, wall_culled = 0, wall_delaunay = 0, cpu_near = 0;
  double lost_weight = 0, ref_weight = 0;
  FeatureTimings st{};
  long frames = 0, peak_sum = 0, peak_max = 0;
  long body_sites = 0, object_sites = 0, shell_sites = 0, sites_full = 0, valid = 0;
  std::vector<FrameFeature> feats;
  std::vector<size_t> clip_of;
  std::vector<double> culled_vs_full;  // frame_distance(culled, full) per valid frame
  for (size_t si = 0; si < d.sets.size(); ++si) {
    Set& s = d.sets[si];
    for (const RigFrame& f : s.frames) {
      const FrameIbs a = s.culled->analyse(f);  // the culled sites, for the Delaunay baseline
      const FrameIbs b = s.full->analyse(f);
      body_sites += a.sites.body;
      object_sites += a.sites.object;
      shell_sites += a.sites.shell();
      sites_full += static_cast<long>(b.sites.points.size());
      if (a.feature.valid) {
        ++valid;
        feats.push_back(a.feature);
        clip_of.push_back(si);
        if (b.feature.valid) culled_vs_full.push_back(frame_distance(a.feature, b.feature, FeatureConfig{}));
      }
      for (int r = 0; r < reps; ++r) {
        double c0 = cpu_now(), w0 = wall_now();
        if (!a.sites.points.empty()) benchmark::DoNotOptimize(delaunay_only(a.sites.points));
        cpu_delaunay += cpu_now() - c0;
        wall_delaunay += wall_now() - w0;
        const long base = g_heap.load();
        g_peak.store(base);
        FeatureTimings t;
        c0 = cpu_now();
        w0 = wall_now();
        benchmark::DoNotOptimize(s.culled->compute(f, &t));
        cpu_culled += cpu_now() - c0;
        wall_culled += wall_now() - w0;
        const long peak = g_peak.load() - base;
        peak_sum += peak;
        peak_max = std::max(peak_max, peak);
        st.transform += t.transform;
        st.cull += t.cull;
        st.qhull += t.qhull;
        st.ridge_walk += t.ridge_walk;
        st.weights += t.weights;
        st.pfh += t.pfh;
        c0 = cpu_now();
        benchmark::DoNotOptimize(s.full->compute(f));
        cpu_full += cpu_now() - c0;
        if (s.near_shell) {
          c0 = cpu_now();
          const FrameFeature nf = s.near_shell->compute(f);
          cpu_near += cpu_now() - c0;
          if (r == 0 && a.feature.valid) {
            ref_weight += a.feature.ibs.weight;
            lost_weight += std::max(0.0, a.feature.ibs.weight - (nf.valid ? nf.ibs.weight : 0.0));
          }
        }
        ++frames;
      }
    }
  }
  const double per = 1e3 / frames, nf = static_cast<double>(d.frames());
  std::printf("\n== bench_feature summary: %s, %zu frames x %d repetitions, %ld valid ==\n",
              d.source.c_str(), d.frames(), reps, valid);
  std::printf("sites per frame: culled %.0f (body %.0f, object %.0f, shell %.0f), full %.0f\n",
              (body_sites + object_sites + shell_sites) / nf, body_sites / nf, object_sites / nf,
              shell_sites / nf, sites_full / nf);
  std::printf("stage ms per frame (wall): transform %.3f  cull %.3f  qhull %.3f  ridge walk %.3f  "
              "weights %.3f  pfh %.3f  (whole frame %.3f wall, %.3f CPU)\n",
              st.transform * per, st.cull * per, st.qhull * per, st.ridge_walk * per,
              st.weights * per, st.pfh * per, wall_culled * per, cpu_culled * per);
  std::printf("(a) whole frame / qhull Delaunay alone on the same sites = %.2f CPU, %.2f wall "
              "(goal <= 1.3)\n",
              cpu_culled / cpu_delaunay, wall_culled / wall_delaunay);
  std::printf("(b) full input / culled input = %.2fx CPU (goal >= 3x)\n", cpu_full / cpu_culled);
  if (cpu_near > 0)
    std::printf("(c) shell at %.1f x diagonal / at %.1f (before issue 13) = %.3f CPU (goal <= 1.10); the "
                "near shell lost %.2f%% of these frames' IBS weight\n",
                PipelineConfig{}.ibs.shell_radius_factor, kNearShellFactor, cpu_culled / cpu_near,
                ref_weight > 0 ? 100.0 * lost_weight / ref_weight : 0.0);
  std::printf("frames per second per core = %.1f CPU, %.1f wall (goal >= 30)\n", frames / cpu_culled,
              frames / wall_culled);
#if BISECTOR_COUNT_HEAP
  std::printf("peak heap per frame: mean %.2f MB, max %.2f MB\n", peak_sum / 1e6 / frames,
              peak_max / 1e6);
#else
  std::printf("peak heap per frame: not measured (sanitizer build)\n");
#endif
  std::vector<double> dm_all, dp_all, dm_clip, dp_clip;
  for (size_t i = 0; i < feats.size(); ++i)
    for (size_t j = i + 1; j < feats.size(); ++j) {
      const double dm = d_multi(feats[i], feats[j], FeatureConfig{});
      const double dp = d_pfh(feats[i], feats[j]);
      dm_all.push_back(dm);
      dp_all.push_back(dp);
      if (clip_of[i] == clip_of[j]) {
        dm_clip.push_back(dm);
        dp_clip.push_back(dp);
      }
    }
  const Spread ma = spread(dm_all), pa = spread(dp_all), mc = spread(dm_clip), pc = spread(dp_clip);
  {
    std::vector<double> d_all;
    for (size_t i = 0; i < feats.size(); ++i)
      for (size_t j = i + 1; j < feats.size(); ++j) d_all.push_back(frame_distance(feats[i], feats[j], FeatureConfig{}));
    const Spread cf = spread(culled_vs_full), da = spread(d_all);
    std::printf("culled vs full (cull_weight %g): frame distance d (eq. 5) max %.3g, median %.3g = %.3f%% of "
                "the median inter-frame d %.4g (goal < 1%%)\n",
                bench_culled_config().ibs.cull_weight, cf.max, cf.median,
                da.median > 0 ? 100.0 * cf.max / da.median : 0.0, da.median);
  }
  std::printf("d_multi min/median/max: all %zu pairs %.4f / %.4f / %.4f, within clips %.4f / %.4f / "
              "%.4f (paper 0..0.646)\n",
              dm_all.size(), ma.min, ma.median, ma.max, mc.min, mc.median, mc.max);
  std::printf("d_PFH   min/median/max: all %zu pairs %.5f / %.5f / %.5f, within clips %.5f / %.5f / "
              "%.5f (paper 0..0.0159)\n",
              dp_all.size(), pa.min, pa.median, pa.max, pc.min, pc.median, pc.max);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  summary();
  return 0;
}
