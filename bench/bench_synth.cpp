// Generating the synthetic dataset: the 185-clip default at 120 Hz (goal: under a minute on
// the 2-core build machine), reported as generated session-seconds per wall second.
#include <benchmark/benchmark.h>

#include <bisector/synth/generator.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

using namespace bisector::synth;

static void BM_SynthDataset185(benchmark::State& state) {
  const std::string dir =
      (std::filesystem::temp_directory_path() / "bisector_bench_synth").string();
  double session_s = 0, wall = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    DatasetOptions o;
    o.threads = static_cast<int>(state.range(0));
    const auto rep = generate_dataset(dir, o);
    wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    session_s = rep.session_seconds;
  }
  state.counters["session_s"] = session_s;
  state.counters["x_real_time"] = session_s / wall;
  std::printf("synth dataset (185 clips, 120 Hz, %d threads): %.1f s wall for %.1f s of sessions = %.0fx real time (goal: < 60 s)\n",
              static_cast<int>(state.range(0)), wall, session_s, session_s / wall);
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_SynthDataset185)->Arg(1)->Arg(2)->Iterations(1)->Unit(benchmark::kSecond);

BENCHMARK_MAIN();
