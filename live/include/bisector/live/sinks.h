// Sinks of the live pipeline: a console line, JSON lines, and the database's interaction log.
#pragma once

#include <bisector/recognizer/database.h>
#include <bisector/recognizer/log_writer.h>
#include <bisector/live/pipeline.h>

#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace bisector::live {

/// Prints events as they happen, and on a terminal a live status line (current best
/// candidate, stream time, counters) that is rewritten in place.
class ConsoleSink : public EventSink {
 public:
  explicit ConsoleSink(std::FILE* out = stdout, bool status_line = true);
  void on_event(const recognizer::InteractionEvent& e) override;
  void on_tick(const Tick& t) override;
  void close(const LiveCounters& c) override;
  /// More text for the status line (the interaction log's backlog); empty: nothing shown.
  void add_status(std::function<std::string()> more) { more_ = std::move(more); }

 private:
  void clear_status();
  std::FILE* out_;
  std::function<std::string()> more_;
  bool status_;
  bool status_shown_ = false;
};

/// One JSON object per line per event (and, with `features`, per feature frame).
class JsonLinesSink : public EventSink {
 public:
  /// `path` "-" is stdout. Throws BisectorError if the file cannot be created.
  explicit JsonLinesSink(const std::string& path, bool features = false);
  ~JsonLinesSink() override;
  void on_event(const recognizer::InteractionEvent& e) override;
  void on_feature(const pipeline::FrameFeature& f) override;
  void on_provisional(const recognizer::ProvisionalLabel& p) override;
  void close(const LiveCounters& c) override;

 private:
  std::FILE* f_ = nullptr;
  bool own_ = false;
  bool features_;
};

/// Writes every event into the database's interaction log through a LogWriter (its own
/// thread: a slow, locked or unreachable database never holds up the recognizer, and no event
/// is lost: they wait in memory, then in the spill file, until the database takes them).
/// close() waits up to `close_timeout_s` for the backlog, then leaves the rest in the spill.
class DatabaseLogSink : public EventSink {
 public:
  DatabaseLogSink(std::string db_target, std::string source_name, recognizer::LogWriterOptions opts = {},
                  double close_timeout_s = 10.0);
  void on_event(const recognizer::InteractionEvent& e) override;
  void close(const LiveCounters& c) override;
  /// Ids of the entries written so far.
  std::vector<int64_t> logged() const { return writer_.written_ids(); }
  recognizer::LogWriterStatus status() const { return writer_.status(); }
  /// "log: 12 pending (unreachable)" while entries wait; empty when none do.
  std::string status_text() const;

 private:
  std::string source_;
  double close_timeout_s_;
  recognizer::LogWriter writer_;
};

/// Keeps the events in memory (tests, the demo's final comparison), and with `keep_features`
/// every feature frame too (for re-running the recognizer with other settings).
class CollectSink : public EventSink {
 public:
  explicit CollectSink(bool keep_features = false) : keep_features_(keep_features) {}
  void on_event(const recognizer::InteractionEvent& e) override { events.push_back(e); }
  void on_provisional(const recognizer::ProvisionalLabel& p) override { provisional.push_back(p); }
  void on_feature(const pipeline::FrameFeature& f) override {
    if (keep_features_) features.push_back(f);
  }
  std::vector<recognizer::InteractionEvent> events;
  std::vector<recognizer::ProvisionalLabel> provisional;
  std::vector<pipeline::FrameFeature> features;

 private:
  bool keep_features_;
};

/// JSON of one event (no key-frames), shared by the sinks and `bisector live --json`.
std::string event_json(const recognizer::InteractionEvent& e);
/// JSON of a provisional label change: {"type":"provisional","time":..,"label":..,...}.
std::string provisional_json(const recognizer::ProvisionalLabel& p);
/// The counters as a human-readable block.
std::string counters_text(const LiveCounters& c);

}  // namespace bisector::live
