// `bisector record --source SPEC -o FILE [--seconds N] [--candump LOG]`: records any source
// to a session file until the source ends, N seconds of data are in, or Ctrl-C; the file is
// closed cleanly in every case (and a crash loses at most the last 0.1 s chunk). From a CAN
// source, --candump also keeps every raw frame in a log that canplayer accepts.
#include <bisector/drivers/open.h>
#include <bisector/replay/session.h>
#include <bisector/live/sources.h>

#include <spdlog/spdlog.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>

#include "commands.h"

namespace bisector::apps {
namespace {

std::atomic<bool> g_interrupted{false};
extern "C" void on_interrupt(int) { g_interrupted.store(true); }

// SIGINT/SIGTERM set a flag the loop polls (reads time out every 100 ms); SA_RESETHAND lets
// a second Ctrl-C kill a stuck program the usual way.
class InterruptGuard {
 public:
  InterruptGuard() {
    g_interrupted = false;
    struct sigaction sa {};
    sa.sa_handler = on_interrupt;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~InterruptGuard() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

struct RecordArgs {
  std::string source;
  std::string output;
  double seconds = 0.0;
  std::string rig_path;
  std::string subject, object, notes;
  std::string candump;
};

void run_record(const RecordArgs& a) {
  // First, before anything slow (reading a replay, opening a device, writing the header): a
  // Ctrl-C at any moment from here on ends in a closed, readable file, never in the default
  // action killing the program half-way.
  InterruptGuard guard;
  std::string spec = a.source;
  if (!a.candump.empty()) {
    // The CAN sources write the log themselves, frame by frame as they read it.
    auto with_log = drivers::with_candump_log(spec, a.candump);
    if (!with_log.ok()) throw BisectorError(with_log.error());
    spec = *with_log;
  }
  auto opened = live::open_source(spec);
  if (!opened.ok()) throw BisectorError(opened.error());
  std::unique_ptr<drivers::Source> src = std::move(opened.value());

  const RigConfig rig = live::rig_for(a.rig_path, *src);
  // A copy of a recording keeps its metadata (subject, object, notes, generator parameters).
  const drivers::StreamInfo info = src->stream_info();
  replay::SessionMetadata meta{info.subject, info.object, info.notes, 0.0, info.extra};
  if (!a.subject.empty()) meta.subject = a.subject;
  if (!a.object.empty()) meta.object = a.object;
  if (!a.notes.empty()) meta.notes = a.notes;
  if (meta.subject.empty()) meta.subject = rig.subject;
  if (meta.object.empty() && rig.object) meta.object = rig.object->name;
  if (src->nominal_rate() > 0.0) meta.sample_rate = src->nominal_rate();
  meta.extra["recorded_from"] = src->describe();

  replay::SessionWriter writer(a.output, meta, rig);
  spdlog::info("recording {} to {}{}", src->describe(), a.output,
               a.seconds > 0 ? fmt::format(" for {} s", a.seconds) : std::string());
  drivers::SampleBatch batch;
  uint64_t events = 0;
  bool have_first = false, done = false;
  double first = 0.0, last = 0.0;
  while (!done && !g_interrupted.load()) {
    batch.clear();
    const drivers::ReadStatus st = src->read(batch, std::chrono::milliseconds(100));
    for (const auto& e : batch.events) {
      writer.write_event(e);
      ++events;
    }
    for (const SensorSample& s : batch.samples) {
      if (!have_first) {
        first = s.host_time;
        have_first = true;
      }
      if (a.seconds > 0.0 && s.host_time - first >= a.seconds) {
        done = true;
        break;
      }
      writer.write(s);
      last = s.host_time;
    }
    if (st == drivers::ReadStatus::end) break;
    if (st == drivers::ReadStatus::timeout) writer.flush();  // quiet source: don't sit on data
  }
  src->stop();
  // A copy of a session keeps the labelled segments that lie in what was copied (replay keeps
  // host times; a looped replay keeps those of its first pass).
  if (have_first) {
    for (const auto& l : info.labels)
      if (l.start >= first && l.end <= last) writer.annotate(replay::Annotation{0, l.start, l.end, l.label, l.object});
  }
  writer.close();
  std::printf("recorded %llu samples, %llu events, %.3f s of data to %s (%llu bytes)%s\n",
              (unsigned long long)writer.samples_written(), (unsigned long long)events,
              have_first ? last - first : 0.0, a.output.c_str(),
              (unsigned long long)writer.bytes_written(),
              g_interrupted.load() ? " (interrupted)" : "");
  if (!a.candump.empty()) {
    src.reset();  // closes the log
    std::printf("wrote the CAN frames read to %s (candump -l format)\n", a.candump.c_str());
  }
}

}  // namespace

void register_record(CLI::App& app) {
  auto a = std::make_shared<RecordArgs>();
  auto* cmd = app.add_subcommand(
      "record",
      "Record a sample source to a session file until the source ends, --seconds of data are "
      "in, or Ctrl-C (the file is always closed cleanly; a crash loses at most the last "
      "0.1 s)");
  cmd->add_option("--source", a->source,
                  "Where the samples come from. Known kinds:\n" + live::source_usage())
      ->required();
  cmd->add_option("-o,--output", a->output, "The session file to create (overwritten)")->required();
  cmd->add_option("--seconds", a->seconds,
                  "Stop after this many seconds of recorded data (sample time; 0: no limit)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--rig", a->rig_path,
                  "Rig TOML to store in the session (default: the source's rig, else the "
                  "bundled config/rig/default.toml)");
  cmd->add_option("--subject", a->subject, "Subject name stored in the header");
  cmd->add_option("--object", a->object, "Object name stored in the header");
  cmd->add_option("--notes", a->notes, "Free-text notes stored in the header");
  cmd->add_option("--candump", a->candump,
                  "CAN sources (can:IFACE, candump:FILE): also write every frame read to this "
                  "log in candump -l format, which canplayer plays back (it may hold a few "
                  "frames past --seconds)");
  cmd->callback([a] { run_record(*a); });
}

}  // namespace bisector::apps
