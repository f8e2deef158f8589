// Codec decode throughput as a multiple of the live data rate (16 sensors at 240 Hz): the
// Polhemus byte codec, the CAN hub codec, candump line parsing + decoding, and the same read
// from a log file through CandumpReader (what `candump:FILE` does). Each benchmark
// reports x_realtime = seconds of live data decoded per second of CPU; the summary line also
// gives the ratio to a memcpy of the same bytes measured in this run. Goal: > 1000x.
#include <bisector/drivers/canhub/candump.h>
#include <bisector/drivers/canhub/codec.h>
#include <bisector/drivers/emulators/canhub_emulator.h>
#include <bisector/drivers/polhemus/codec.h>

#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <map>

using namespace bisector;
using namespace bisector::drivers;

namespace {

constexpr int kSensors = 16;
constexpr double kRate = 240.0;
constexpr double kSeconds = 10.0;  // of live data per iteration

const std::vector<uint8_t>& polhemus_bytes() {
  static const std::vector<uint8_t> b = [] {
    std::vector<uint8_t> out;
    const auto motion = emulators::default_motion();
    for (uint32_t f = 0; f < kSeconds * kRate; ++f)
      for (int s = 1; s <= kSensors; ++s) {
        const Pose p = *motion(s, f);
        polhemus::DataRecord r;
        r.timestamp_ms = static_cast<uint32_t>(f * 1000 / kRate);
        r.frame_count = f;
        for (int i = 0; i < 3; ++i) r.position[i] = float(p.position[i] * 100);
        r.quaternion = {float(p.orientation.w()), float(p.orientation.x()),
                        float(p.orientation.y()), float(p.orientation.z())};
        polhemus::append_data_record(out, polhemus::Family::liberty, uint8_t(s), r);
      }
    return out;
  }();
  return b;
}

const std::vector<canhub::CanFrame>& hub_frames_10s() {
  static const std::vector<canhub::CanFrame> v = [] {
    std::vector<canhub::CanFrame> out;
    const auto motion = emulators::default_motion();
    for (uint32_t f = 0; f < kSeconds * kRate; ++f) {
      auto fr =
          emulators::hub_frames(uint16_t(f), uint32_t(f * 1e6 / kRate), kSensors, kRate, motion, f);
      out.insert(out.end(), fr.begin(), fr.end());
    }
    return out;
  }();
  return v;
}

const std::vector<std::string>& candump_lines() {
  static const std::vector<std::string> v = [] {
    std::vector<std::string> out;
    uint64_t k = 0;
    for (const auto& f : hub_frames_10s()) {
      canhub::CandumpRecord r;
      r.seconds = 1700000000 + int64_t(k / 8000);
      r.nanos = uint32_t((k % 8000) * 125000);
      r.frame = f;
      out.push_back(canhub::format_candump_line(r));
      ++k;
    }
    return out;
  }();
  return v;
}

// The lines above as a log file (in the temp directory; main removes it).
const std::string& candump_file() {
  static const std::string path = [] {
    const std::string p =
        (std::filesystem::temp_directory_path() / "bisector_bench_codecs.log").string();
    std::FILE* f = std::fopen(p.c_str(), "wb");
    for (const auto& l : candump_lines()) {
      std::fwrite(l.data(), 1, l.size(), f);
      std::fputc('\n', f);
    }
    std::fclose(f);
    return p;
  }();
  return path;
}

// Reads and decodes the whole log file; false if a line fails to parse.
bool decode_candump_file(SampleBatch& out) {
  auto rd = canhub::CandumpReader::open(candump_file());
  if (!rd) return false;
  canhub::HubCodec c;
  out.clear();
  for (;;) {
    auto r = (*rd)->next();
    if (!r) return false;
    if (!*r) break;
    c.feed((*r)->frame, (*r)->time(), out);
  }
  c.flush(out);
  return true;
}

std::map<std::string, double> g_ratio;  // name -> x_realtime, for the summary

void report(benchmark::State& st, const char* name) {
  const double x = kSeconds * static_cast<double>(st.iterations());
  st.counters["x_realtime"] = benchmark::Counter(x, benchmark::Counter::kIsRate);
  st.counters["samples_per_s"] =
      benchmark::Counter(x * kRate * kSensors, benchmark::Counter::kIsRate);
  (void)name;
}

void BM_memcpy_baseline(benchmark::State& st) {
  const auto& b = polhemus_bytes();
  std::vector<uint8_t> dst(b.size());
  for (auto _ : st) {
    std::memcpy(dst.data(), b.data(), b.size());
    benchmark::DoNotOptimize(dst.data());
    benchmark::ClobberMemory();
  }
  report(st, "memcpy");
}

void BM_polhemus_decode(benchmark::State& st) {
  const auto& b = polhemus_bytes();
  SampleBatch out;
  out.samples.reserve(kSensors * kRate * kSeconds);
  for (auto _ : st) {
    polhemus::Codec c;
    out.clear();
    double t = 0;
    // USB-sized reads with host arrival times: the live path, clock filter included.
    for (size_t i = 0; i < b.size(); i += 4096) {
      c.feed({b.data() + i, std::min<size_t>(4096, b.size() - i)}, t, out);
      t += 4096.0 / (48.0 * kSensors * kRate);
    }
    benchmark::DoNotOptimize(out.samples.data());
  }
  report(st, "polhemus");
}

void BM_canhub_decode(benchmark::State& st) {
  const auto& frames = hub_frames_10s();
  SampleBatch out;
  for (auto _ : st) {
    canhub::HubCodec c;
    out.clear();
    double t = 0;
    for (const auto& f : frames) {
      c.feed(f, t, out);
      t += 1.0 / (kRate * (2 * kSensors + 1));
    }
    c.flush(out);
    benchmark::DoNotOptimize(out.samples.data());
  }
  report(st, "canhub");
}

void BM_candump_parse_decode(benchmark::State& st) {
  const auto& lines = candump_lines();
  SampleBatch out;
  for (auto _ : st) {
    canhub::HubCodec c;
    out.clear();
    uint64_t n = 0;
    for (const auto& l : lines) {
      auto r = canhub::parse_candump_line(l, "bench", ++n);
      c.feed(r->frame, r->time(), out);
    }
    c.flush(out);
    benchmark::DoNotOptimize(out.samples.data());
  }
  report(st, "candump");
}

void BM_candump_file_decode(benchmark::State& st) {
  SampleBatch out;
  for (auto _ : st) {
    if (!decode_candump_file(out)) st.SkipWithError("the log did not parse");
    benchmark::DoNotOptimize(out.samples.data());
  }
  report(st, "candump-file");
}

BENCHMARK(BM_memcpy_baseline)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_polhemus_decode)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_canhub_decode)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_candump_parse_decode)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_candump_file_decode)->Unit(benchmark::kMillisecond);

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

// Times one decode of the 10 s fixture directly, for the summary line: thread CPU time, the
// best of 5 (the build machine is shared, and wall time there says more about the neighbours).
template <typename F>
double seconds_of(F&& f) {
  double best = 1e300;
  for (int i = 0; i < 5; ++i) {
    const double a = thread_cpu_seconds();
    f();
    best = std::min(best, thread_cpu_seconds() - a);
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  const auto& b = polhemus_bytes();
  std::vector<uint8_t> dst(b.size());
  const double t_copy = seconds_of([&] {
    std::memcpy(dst.data(), b.data(), b.size());
    benchmark::DoNotOptimize(dst.data());
  });
  SampleBatch out;
  const double t_pol = seconds_of([&] {
    polhemus::Codec c;
    out.clear();
    for (size_t i = 0; i < b.size(); i += 4096)
      c.feed({b.data() + i, std::min<size_t>(4096, b.size() - i)}, i * 1e-6, out);
  });
  const double t_hub = seconds_of([&] {
    canhub::HubCodec c;
    out.clear();
    double t = 0;
    for (const auto& f : hub_frames_10s()) c.feed(f, t += 1e-4, out);
    c.flush(out);
  });
  const double t_dump = seconds_of([&] {
    canhub::HubCodec c;
    out.clear();
    uint64_t n = 0;
    for (const auto& l : candump_lines()) {
      auto r = canhub::parse_candump_line(l, "bench", ++n);
      c.feed(r->frame, r->time(), out);
    }
  });
  const double t_file = seconds_of([&] { decode_candump_file(out); });
  std::printf(
      "summary: decode throughput vs live rate (16 sensors x 240 Hz, CPU time): polhemus %.0fx, "
      "canhub %.0fx, candump %.0fx (from a file %.0fx) real time (goal > 1000x); polhemus "
      "decode is %.1fx slower than a memcpy of its bytes in this run\n",
      kSeconds / t_pol, kSeconds / t_hub, kSeconds / t_dump, kSeconds / t_file, t_pol / t_copy);
  std::filesystem::remove(candump_file());
  benchmark::Shutdown();
  return 0;
}
