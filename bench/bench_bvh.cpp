// BVH import throughput on a real CMU clip: frames/s and as a multiple of the clip's own
// real-time rate, split into parse, forward kinematics + sensor poses, and session writing.
// The baseline each ratio refers to is the clip's real-time frame rate (frames / duration).
#include <benchmark/benchmark.h>
#include <bisector/replay/bvh_import.h>
#include <bisector/replay/session.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace bisector;
using namespace bisector::replay;

namespace {

const std::string kClip = std::string(BISECTOR_SHARED_DATA) + "/cmu/131_01.bvh";

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string out_path() {
  return (std::filesystem::temp_directory_path() / "bench_bvh.session").string();
}

// Sets frames/s and "x_realtime" (= frames/s * frame time) counters.
void rate(benchmark::State& st, int frames, double frame_time) {
  st.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames),
                                                   benchmark::Counter::kIsIterationInvariantRate);
  st.counters["x_realtime"] =
      benchmark::Counter(frames * frame_time, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_bvh_parse(benchmark::State& st) {
  const std::string text = read_text(kClip);
  if (text.empty()) return st.SkipWithError(("no CMU data at " + kClip).c_str());
  int frames = 0;
  double ft = 0;
  for (auto _ : st) {
    auto c = parse_bvh(text, kClip);
    benchmark::DoNotOptimize(c);
    frames = c->frame_count;
    ft = c->frame_time;
  }
  rate(st, frames, ft);
  st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * text.size()));
}

void BM_bvh_resolve(benchmark::State& st) {  // mapping, rig, floor calibration (one FK pass)
  auto c = load_bvh(kClip);
  if (!c) return st.SkipWithError(c.error().to_string().c_str());
  for (auto _ : st) {
    auto im = BvhImporter::create(*c, {});
    benchmark::DoNotOptimize(im);
  }
  rate(st, c->frame_count, c->frame_time);
}

void BM_bvh_fk_sensors(benchmark::State& st) {
  auto c = load_bvh(kClip);
  if (!c) return st.SkipWithError(c.error().to_string().c_str());
  auto im = BvhImporter::create(*c, {});
  std::array<Pose, kBoneCount> bones;
  std::vector<Pose> scratch;
  std::vector<SensorSample> out;
  out.reserve(static_cast<size_t>(c->frame_count) * kBoneCount);
  for (auto _ : st) {
    out.clear();
    for (int f = im->first_frame(); f < c->frame_count; ++f) {
      im->bone_poses(f, bones, scratch);
      im->body_samples(f, bones, out);
    }
    benchmark::DoNotOptimize(out.data());
  }
  rate(st, c->frame_count, c->frame_time);
}

void BM_bvh_write(benchmark::State& st) {
  auto c = load_bvh(kClip);
  if (!c) return st.SkipWithError(c.error().to_string().c_str());
  auto im = BvhImporter::create(*c, {});
  std::array<Pose, kBoneCount> bones;
  std::vector<Pose> scratch;
  std::vector<SensorSample> samples;
  for (int f = im->first_frame(); f < c->frame_count; ++f) {
    im->bone_poses(f, bones, scratch);
    im->body_samples(f, bones, samples);
  }
  SessionMetadata meta;
  meta.sample_rate = 1.0 / c->frame_time;
  for (auto _ : st) {
    SessionWriter w(out_path(), meta, im->rig());
    w.write(samples);
    w.close();
  }
  rate(st, c->frame_count, c->frame_time);
}

void BM_bvh_import_total(benchmark::State& st) {
  if (!std::filesystem::exists(kClip)) return st.SkipWithError(("no CMU data at " + kClip).c_str());
  BvhImportRequest req;
  req.bvh_path = kClip;
  req.output = out_path();
  int frames = 0;
  for (auto _ : st) {
    auto r = import_bvh_session(req);
    if (!r) return st.SkipWithError(r.error().to_string().c_str());
    frames = r->frames + r->first_frame;
  }
  auto c = load_bvh(kClip);
  rate(st, frames, c->frame_time);
}

BENCHMARK(BM_bvh_parse)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_bvh_resolve)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_bvh_fk_sensors)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_bvh_write)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_bvh_import_total)->Unit(benchmark::kMillisecond);

// One summary line: the split of a whole import, each stage timed in this process.
void summary() {
  auto c0 = load_bvh(kClip);
  if (!c0) return;
  using clk = std::chrono::steady_clock;
  const std::string text = read_text(kClip);
  const int reps = 5;
  double t_parse = 0, t_resolve = 0, t_fk = 0, t_write = 0;
  for (int r = 0; r < reps; ++r) {
    auto t0 = clk::now();
    auto c = parse_bvh(text, kClip);
    auto t1 = clk::now();
    auto im = BvhImporter::create(*c, {});
    auto t2 = clk::now();
    std::array<Pose, kBoneCount> bones;
    std::vector<Pose> scratch;
    std::vector<SensorSample> s;
    for (int f = im->first_frame(); f < c->frame_count; ++f) {
      im->bone_poses(f, bones, scratch);
      im->body_samples(f, bones, s);
    }
    auto t3 = clk::now();
    {
      SessionWriter w(out_path(), {}, im->rig());
      w.write(s);
      w.close();
    }
    auto t4 = clk::now();
    auto sec = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
    t_parse += sec(t0, t1);
    t_resolve += sec(t1, t2);
    t_fk += sec(t2, t3);
    t_write += sec(t3, t4);
  }
  const double total = t_parse + t_resolve + t_fk + t_write;
  const double clip_s = c0->frame_count * c0->frame_time * reps;
  std::printf(
      "bvh import %s (%d frames, %.1f s of motion): %.0fx real time, %.0f frames/s; split: "
      "parse %.0f%%, resolve+floor %.0f%%, FK+sensors %.0f%%, write %.0f%%\n",
      std::filesystem::path(kClip).filename().c_str(), c0->frame_count,
      c0->frame_count * c0->frame_time, clip_s / total, c0->frame_count * reps / total,
      100 * t_parse / total, 100 * t_resolve / total, 100 * t_fk / total, 100 * t_write / total);
  std::filesystem::remove(out_path());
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
