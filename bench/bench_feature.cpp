// The feature engine at the default density: time per stage, and the ratios that matter for
// running live — (a) a whole frame against qhull's Delaunay alone on the same sites (goal
// <= 1.3), (b) full against culled input (goal >= 3x), frames per second per core (goal >= 30)
// — plus peak heap memory per frame and the observed ranges of d_multi and d_PFH.
// Frames: the synthetic dataset's clips (replay/synth.h), else CMU BVH with a scripted box.
#include <bisector/pipeline/feature.h>
#include <bisector/pipeline/ibs.h>
#include <bisector/replay/synth.h>
#include <bisector/replay/synth_objects.h>

#include "../tests/pipeline/feature_test_support.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <malloc.h>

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
};

struct Data {
  std::string source;
  std::vector<Set> sets;
  size_t frames() const {
    size_t n = 0;
    for (const auto& s : sets) n += s.frames.size();
    return n;
  }
};

// A few clips of the synthetic dataset, different objects and classes, 8 frames each.
bool synthetic_sets(Data& d) {
  namespace synth = replay::synth;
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
  PipelineConfig culled_cfg, full_cfg;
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
    s.culled = std::make_unique<FeatureEngine>(s.rig, culled_cfg);
    s.full = std::make_unique<FeatureEngine>(s.rig, full_cfg);
    d.sets.push_back(std::move(s));
  }
  d.source = "synthetic dataset (replay::synth), " + std::to_string(d.sets.size()) + " clips";
  return !d.sets.empty();
}

bool cmu_sets(Data& d) {
  PipelineConfig culled_cfg, full_cfg;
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

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The summary the goals are judged on: same frames, same process, one core.
void summary() {
  Data& d = data();
  if (d.sets.empty()) {
    std::printf("bench_feature: no frames (no synthetic generator, no CMU data): nothing measured\n");
    return;
  }
  const int reps = 3;
  double t_culled = 0, t_full = 0, t_delaunay = 0;
  FeatureTimings st{};
  long frames = 0, peak_sum = 0, peak_max = 0;
  long sites_culled = 0, sites_full = 0, valid = 0;
  std::vector<FrameFeature> feats;
  for (auto& s : d.sets)
    for (const RigFrame& f : s.frames) {
      const FrameIbs a = s.culled->analyse(f);  // the culled sites, for the Delaunay baseline
      const FrameIbs b = s.full->analyse(f);
      sites_culled += static_cast<long>(a.sites.points.size());
      sites_full += static_cast<long>(b.sites.points.size());
      if (a.feature.valid) {
        ++valid;
        feats.push_back(a.feature);
      }
      for (int r = 0; r < reps; ++r) {
        auto t0 = std::chrono::steady_clock::now();
        if (!a.sites.points.empty()) benchmark::DoNotOptimize(delaunay_only(a.sites.points));
        t_delaunay += seconds(t0);
        const long base = g_heap.load();
        g_peak.store(base);
        FeatureTimings t;
        t0 = std::chrono::steady_clock::now();
        benchmark::DoNotOptimize(s.culled->compute(f, &t));
        t_culled += seconds(t0);
        const long peak = g_peak.load() - base;
        peak_sum += peak;
        peak_max = std::max(peak_max, peak);
        st.transform += t.transform;
        st.cull += t.cull;
        st.qhull += t.qhull;
        st.ridge_walk += t.ridge_walk;
        st.weights += t.weights;
        st.pfh += t.pfh;
        t0 = std::chrono::steady_clock::now();
        benchmark::DoNotOptimize(s.full->compute(f));
        t_full += seconds(t0);
        ++frames;
      }
    }
  const double per = 1e3 / frames;
  std::printf("\n== bench_feature summary: %s, %zu frames x %d repetitions, %ld valid ==\n",
              d.source.c_str(), d.frames(), reps, valid);
  std::printf("sites per frame: culled %.0f, full %.0f\n", double(sites_culled) / d.frames(),
              double(sites_full) / d.frames());
  std::printf("stage ms per frame: transform %.3f  cull %.3f  qhull %.3f  ridge walk %.3f  "
              "weights %.3f  pfh %.3f  (whole frame %.3f)\n",
              st.transform * per, st.cull * per, st.qhull * per, st.ridge_walk * per,
              st.weights * per, st.pfh * per, t_culled * per);
  std::printf("(a) whole frame / qhull Delaunay alone on the same sites = %.2f (goal <= 1.3)\n",
              t_culled / t_delaunay);
  std::printf("(b) full input / culled input = %.2fx (goal >= 3x)\n", t_full / t_culled);
  std::printf("frames per second per core = %.1f (goal >= 30)\n", frames / t_culled);
#if BISECTOR_COUNT_HEAP
  std::printf("peak heap per frame: mean %.2f MB, max %.2f MB\n", peak_sum / 1e6 / frames,
              peak_max / 1e6);
#else
  std::printf("peak heap per frame: not measured (sanitizer build)\n");
#endif
  double dm_max = 0, dp_max = 0, dm_min = 1e9, dp_min = 1e9;
  for (size_t i = 0; i < feats.size(); ++i)
    for (size_t j = i + 1; j < feats.size(); ++j) {
      const double dm = d_multi(feats[i], feats[j], FeatureConfig{});
      const double dp = d_pfh(feats[i], feats[j]);
      dm_max = std::max(dm_max, dm);
      dp_max = std::max(dp_max, dp);
      dm_min = std::min(dm_min, dm);
      dp_min = std::min(dp_min, dp);
    }
  std::printf("observed over %zu frame pairs: d_multi %.4f..%.4f (paper 0..0.646), "
              "d_PFH %.5f..%.5f (paper 0..0.0159)\n",
              feats.size() * (feats.size() - 1) / 2, dm_min, dm_max, dp_min, dp_max);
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
