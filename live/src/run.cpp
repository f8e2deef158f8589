// Wiring a source, the database and the sinks into one live run.
#include <bisector/live/run.h>

#include <bisector/live/sinks.h>
#include <bisector/live/sources.h>
#include <bisector/recognizer/online_setup.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <spdlog/spdlog.h>

#include <csignal>
#include <thread>

namespace bisector::live {

namespace {

/// The recognizer from the database (templates of the rig's object unless told otherwise);
/// none without a database. Records what it was built from in `result`.
std::optional<recognizer::OnlineRecognizer> recognizer_of(const OnlineRunOptions& opts, const RigConfig& rig,
                                                         OnlineRunResult& result) {
  if (opts.db_path.empty()) return std::nullopt;
  std::string object = opts.object;
  if (object.empty() && rig.object) object = rig.object->name;
  if (object == "*") object.clear();
  auto setup = recognizer::load_recognizer(opts.db_path, opts.cfg, object);
  if (!setup) throw BisectorError(setup.error());
  result.thresholds = setup->thresholds;
  result.threshold_origin = setup->threshold_origin;
  result.templates = setup->templates.size();
  result.object = setup->object;
  recognizer::RecognizerOptions ro = recognizer::recognizer_options(opts.cfg);
  ro.emit_other = opts.recognizer.emit_other;
  return recognizer::OnlineRecognizer(std::move(setup->templates), setup->thresholds, opts.cfg, ro);
}

/// Ctrl-C and SIGTERM end the stream while it runs; every stage then drains and the files
/// close cleanly. Gone (its thread joined) when destroyed.
class SignalStop {
 public:
  explicit SignalStop(OnlinePipeline& pipeline) : signals_(io_, SIGINT, SIGTERM) {
    signals_.async_wait([&pipeline](const boost::system::error_code& ec, int sig) {
      if (ec) return;
      spdlog::warn("signal {}: stopping, draining the pipeline", sig);
      pipeline.stop();
    });
    thread_ = std::thread([this] { io_.run(); });
  }
  ~SignalStop() {
    signals_.cancel();
    io_.stop();
    thread_.join();
  }
  SignalStop(const SignalStop&) = delete;
  SignalStop& operator=(const SignalStop&) = delete;

 private:
  boost::asio::io_context io_;
  boost::asio::signal_set signals_;
  std::thread thread_;
};

}  // namespace

OnlineRunResult run_online(const OnlineRunOptions& opts) {
  auto src = open_source(opts.source);
  if (!src) throw BisectorError(src.error());
  drivers::Source& source = **src;

  OnlineRunResult result;
  result.source_description = source.describe();
  const RigConfig rig = rig_for(opts.rig_path, source);
  const drivers::StreamInfo info = source.stream_info();
  result.subject = info.subject;
  for (const auto& a : info.labels) result.truth.push_back({a.label, a.start, a.end});

  LiveOptions lo;
  lo.cfg = opts.cfg;
  lo.recognizer = opts.recognizer;
  lo.record_path = opts.record_path;
  OnlinePipeline pipeline(source, rig, recognizer_of(opts, rig, result), lo);

  CollectSink collect(opts.keep_features);
  pipeline.add_sink(&collect);
  std::optional<ConsoleSink> console;
  if (opts.console) pipeline.add_sink(&console.emplace(stdout, true));
  std::optional<JsonLinesSink> json;
  if (!opts.json_path.empty()) pipeline.add_sink(&json.emplace(opts.json_path, opts.json_features));
  std::optional<DatabaseLogSink> dblog;
  if (!opts.db_path.empty() && opts.log_to_db) {
    recognizer::LogWriterOptions lw;
    lw.spill_path = opts.log_spill;
    pipeline.add_sink(&dblog.emplace(opts.db_path, opts.source, lw));
    if (console) console->add_status([&dblog] { return dblog->status_text(); });
  }
  for (EventSink* sink : opts.sinks) pipeline.add_sink(sink);
  if (opts.on_start) opts.on_start(pipeline);
  {
    std::optional<SignalStop> signals;
    if (opts.handle_signals) signals.emplace(pipeline);
    result.counters = pipeline.run();
  }
  result.events = std::move(collect.events);
  result.provisional = std::move(collect.provisional);
  result.features = std::move(collect.features);
  return result;
}

}  // namespace bisector::live
