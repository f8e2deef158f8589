// Session write and read throughput as a multiple of the real-time data rate of a full rig
// (16 sensors at 240 Hz = 3840 samples/s), with a raw write(2)/read(2) of the same bytes as
// the same-run baseline for what the disk itself allows.
#include <benchmark/benchmark.h>
#include <bisector/replay/session.h>
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>

using namespace bisector;
using namespace bisector::replay;

namespace {

constexpr double kRate = 240.0;
constexpr int kSensors = 16;
constexpr double kSeconds = 20.0;  // of data per iteration

const std::vector<SensorSample>& data() {
  static const std::vector<SensorSample> v = [] {
    std::vector<SensorSample> out;
    const int frames = int(kSeconds * kRate);
    out.reserve(size_t(frames * kSensors));
    for (int f = 0; f < frames; ++f)
      for (int id = 0; id < kSensors; ++id) {
        SensorSample s;
        s.sensor_id = uint16_t(id);
        s.frame_no = uint64_t(f);
        s.host_time = 1000.0 + f / kRate;
        s.device_time = f / kRate;
        s.position = {std::sin(f * 0.01 + id), std::cos(f * 0.02), 1.0 + 0.01 * id};
        s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(f * 0.001, Eigen::Vector3d::UnitZ()));
        out.push_back(s);
      }
    return out;
  }();
  return v;
}

std::string path_for(const char* name) {
  return (std::filesystem::temp_directory_path() / (std::string("bench_session_") + name + ".bsn"))
      .string();
}

double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// Best (fastest) wall and CPU seconds per iteration of each benchmark, for the summary. CPU
// time (user + system of this thread) is shown too because the build machine is shared:
// wall time there includes waiting for a core.
struct Best {
  double seconds = INFINITY;
  double cpu = INFINITY;
  double cpu_start = 0.0;
  void add(double s) {
    seconds = std::min(seconds, s);
    cpu = std::min(cpu, cpu_now() - cpu_start);
  }
  double realtime_x() const { return kSeconds / seconds; }
  double cpu_x() const { return kSeconds / cpu; }
};
Best g_write, g_write_nosync, g_raw_write, g_read, g_scan, g_raw_read;

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

void set_counters(benchmark::State& state) {
  state.counters["x_realtime"] =
      benchmark::Counter(double(state.iterations()) * kSeconds, benchmark::Counter::kIsRate);
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(data().size()) * 88);
}

void write_session(const std::string& path, double sync_interval) {
  SessionWriterOptions o;
  o.sync_interval = sync_interval;
  SessionWriter w(path, SessionMetadata{"bench", "", "", kRate, {}}, default_rig(), o);
  for (const auto& s : data()) w.write(s);
  w.close();
}

void BM_session_write(benchmark::State& state) {
  const std::string path = path_for("write");
  for (auto _ : state) {
    const auto t = std::chrono::steady_clock::now();
    g_write.cpu_start = cpu_now();
    write_session(path, 1.0);
    g_write.add(since(t));
  }
  set_counters(state);
}

void BM_session_write_nosync(benchmark::State& state) {
  const std::string path = path_for("write_nosync");
  for (auto _ : state) {
    const auto t = std::chrono::steady_clock::now();
    g_write_nosync.cpu_start = cpu_now();
    write_session(path, 0.0);
    g_write_nosync.add(since(t));
  }
  set_counters(state);
}

// Baseline: the same number of bytes in 0.1 s pieces with plain write(2), no encoding or CRC.
void BM_raw_write(benchmark::State& state) {
  const std::string path = path_for("raw");
  const size_t chunk = size_t(0.1 * kRate) * kSensors * 88;
  const std::string buf(chunk, 'x');
  const size_t total = data().size() * 88;
  for (auto _ : state) {
    const auto t = std::chrono::steady_clock::now();
    g_raw_write.cpu_start = cpu_now();
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    for (size_t done = 0; done < total; done += chunk)
      if (::write(fd, buf.data(), std::min(chunk, total - done)) < 0) state.SkipWithError("write");
    ::close(fd);
    g_raw_write.add(since(t));
  }
  set_counters(state);
}

void BM_session_read(benchmark::State& state) {
  const std::string path = path_for("read");
  write_session(path, 0.0);
  for (auto _ : state) {
    const auto t = std::chrono::steady_clock::now();
    g_read.cpu_start = cpu_now();
    auto rs = read_session(path);
    if (!rs.ok() || rs->session.samples.size() != data().size()) state.SkipWithError("read");
    benchmark::DoNotOptimize(rs);
    g_read.add(since(t));
  }
  set_counters(state);
}

// Integrity scan: CRCs checked, samples not decoded (what annotate does before appending).
void BM_session_scan(benchmark::State& state) {
  const std::string path = path_for("read");
  if (!std::filesystem::exists(path)) write_session(path, 0.0);
  for (auto _ : state) {
    const auto t = std::chrono::steady_clock::now();
    g_scan.cpu_start = cpu_now();
    auto r = SessionReader::open(path);
    SessionRecord rec;
    uint64_t n = 0;
    while ((*r)->next(rec, false)) ++n;
    benchmark::DoNotOptimize(n);
    g_scan.add(since(t));
  }
  set_counters(state);
}

// Baseline: read(2) of the same file into a buffer.
void BM_raw_read(benchmark::State& state) {
  const std::string path = path_for("read");
  if (!std::filesystem::exists(path)) write_session(path, 0.0);
  std::string buf(1 << 20, '\0');
  for (auto _ : state) {
    const auto t = std::chrono::steady_clock::now();
    g_raw_read.cpu_start = cpu_now();
    const int fd = ::open(path.c_str(), O_RDONLY);
    while (::read(fd, buf.data(), buf.size()) > 0) {
    }
    ::close(fd);
    g_raw_read.add(since(t));
  }
  set_counters(state);
}

BENCHMARK(BM_session_write)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_session_write_nosync)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_raw_write)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_session_read)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_session_scan)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_raw_read)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  auto line = [](const char* what, const Best& b, const Best& base) {
    if (!std::isfinite(b.seconds)) return;
    std::printf("%-30s = %6.0fx real time (16 sensors at 240 Hz) wall, %6.0fx CPU", what,
                b.realtime_x(), b.cpu_x());
    if (std::isfinite(base.seconds))
      std::printf("; raw I/O of the same bytes %.0fx wall", base.realtime_x());
    std::printf("\n");
  };
  std::printf("\nsummary (best iteration; goal > 1000x real time)\n");
  line("session write throughput", g_write, g_raw_write);
  line("session write, no fdatasync", g_write_nosync, g_raw_write);
  line("session read throughput", g_read, g_raw_read);
  line("session integrity scan", g_scan, g_raw_read);
  for (const char* n : {"write", "write_nosync", "raw", "read"})
    std::filesystem::remove(path_for(n));
  return 0;
}
