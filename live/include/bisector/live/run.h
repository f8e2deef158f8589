// One call that runs the live pipeline from a source spec to recognised interactions: what
// `bisector live`, `bisector demo`, `bisector eval-online` and the end-to-end tests share.
#pragma once

#include <bisector/pipeline_config.h>
#include <bisector/recognizer/online_eval.h>
#include <bisector/live/pipeline.h>
#include <bisector/result.h>

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace bisector::live {

struct OnlineRunOptions {
  std::string source;            ///< a source spec (replay:FILE?factor=F, polhemus-usb, can:can0, ...)
  std::string db_path;           ///< the interaction database; empty: features only
  std::string rig_path;          ///< rig for hardware sources (replay uses the session's rig)
  std::string object;            ///< templates of this object only; empty: the rig's object; "*": all
  PipelineConfig cfg;
  recognizer::RecognizerOptions recognizer;
  std::string record_path;       ///< record raw samples here
  std::string json_path;         ///< JSON lines of events ("-" stdout)
  bool json_features = false;    ///< also a JSON line per feature frame
  bool console = true;           ///< print events (and a status line on a terminal)
  bool log_to_db = true;         ///< write events into the database's interaction log
  /// Where logged events wait while the database is unreachable; empty: default_spill_path.
  std::string log_spill;
  bool handle_signals = true;    ///< Ctrl-C / SIGTERM stop the stream and drain
  bool keep_features = false;    ///< return every feature frame in the result
  /// More sinks of the caller's (the Python module's event queue); they must outlive the run.
  std::vector<EventSink*> sinks;
  /// Called with the pipeline just before it runs (so that another thread may stop() it);
  /// the pipeline is gone once run_online returns.
  std::function<void(OnlinePipeline&)> on_start;
};

struct OnlineRunResult {
  std::vector<recognizer::InteractionEvent> events;
  std::vector<recognizer::ProvisionalLabel> provisional;  ///< changes of the provisional label, in time order
  LiveCounters counters;
  std::vector<recognizer::TruthSegment> truth;  ///< the replayed session's annotations, if any
  std::string subject;                          ///< the source's subject (a replayed session's), or empty
  std::map<std::string, double> thresholds;
  std::string threshold_origin;
  size_t templates = 0;
  std::string object;               ///< the object the templates were restricted to, or empty
  std::string source_description;
  std::vector<pipeline::FrameFeature> features;  ///< with keep_features, in time order
};

/// Throws BisectorError on configuration errors (bad spec, missing database, bad rig).
OnlineRunResult run_online(const OnlineRunOptions& opts);

}  // namespace bisector::live
