// Wiring a source, the database and the sinks into one live run.
#include <bisector/live/run.h>

#include <bisector/recognizer/online_setup.h>
#include <bisector/live/sinks.h>
#include <bisector/live/sources.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <spdlog/spdlog.h>

#include <csignal>
#include <thread>

namespace bisector::live {

OnlineRunResult run_online(const OnlineRunOptions& opts) {
  auto src = open_source(opts.source);
  if (!src) throw BisectorError(src.error());
  drivers::Source& source = **src;

  OnlineRunResult result;
  result.source_description = source.describe();
  RigConfig rig;
  if (!opts.rig_path.empty()) {
    auto r = load_rig(opts.rig_path);
    if (!r) throw BisectorError(r.error());
    rig = *r;
  } else if (auto r = source.rig()) {
    rig = *r;
  } else {
    rig = default_rig();
  }
  for (const auto& a : source.stream_info().labels) result.truth.push_back({a.label, a.start, a.end});

  std::optional<recognizer::OnlineRecognizer> rec;
  if (!opts.db_path.empty()) {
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
    rec.emplace(std::move(setup->templates), setup->thresholds, opts.cfg, ro);
  }

  LiveOptions lo;
  lo.cfg = opts.cfg;
  lo.recognizer = opts.recognizer;
  lo.record_path = opts.record_path;
  OnlinePipeline pipeline(source, rig, std::move(rec), lo);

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

  // Ctrl-C and SIGTERM end the stream; every stage then drains and the files close cleanly.
  std::optional<boost::asio::io_context> io;
  std::optional<boost::asio::signal_set> signals;
  std::thread signal_thread;
  if (opts.handle_signals) {
    io.emplace();
    signals.emplace(*io, SIGINT, SIGTERM);
    signals->async_wait([&](const boost::system::error_code& ec, int sig) {
      if (ec) return;
      spdlog::warn("signal {}: stopping, draining the pipeline", sig);
      pipeline.stop();
    });
    signal_thread = std::thread([&] { io->run(); });
  }
  auto finish_signals = [&] {
    if (!opts.handle_signals) return;
    signals->cancel();
    io->stop();
    signal_thread.join();
  };
  try {
    result.counters = pipeline.run();
  } catch (...) {
    finish_signals();
    throw;
  }
  finish_signals();
  result.events = std::move(collect.events);
  result.provisional = std::move(collect.provisional);
  result.features = std::move(collect.features);
  return result;
}

}  // namespace bisector::live
