// `bisector live --monitor`: an EventSink that streams the pipeline to the page through the
// monitor's server. Every call returns at once: messages go into the clients' bounded queues,
// and the IBS is computed on a thread of its own, at a low rate, only while a page is open.
#pragma once

#include <bisector/monitor/server.h>
#include <bisector/pipeline_config.h>
#include <bisector/live/pipeline.h>
#include <bisector/rig.h>

#include <memory>
#include <string>

namespace bisector::monitor {

struct LiveMonitorOptions {
  double pose_rate = 60.0;    ///< Hz (wall clock) of bone-pose frames at most
  double ibs_rate = 2.0;      ///< Hz of IBS frames at most (0: none)
  size_t ibs_bytes = 256u << 10;  ///< byte budget of one IBS frame
  int ibs_level = 1;          ///< the body level the IBS is coloured by, until the page asks
  PipelineConfig cfg;         ///< for the IBS's feature engine
  std::string source;         ///< described to the page
};

class LiveMonitor : public live::EventSink {
 public:
  /// Starts the server (throws BisectorError as Server does).
  LiveMonitor(ServerOptions server, const RigConfig& rig, LiveMonitorOptions opts);
  ~LiveMonitor() override;
  Server& server();

  void on_frame(const RigFrame& f) override;
  void on_event(const recognizer::InteractionEvent& e) override;
  void on_tick(const live::Tick& t) override;
  void on_provisional(const recognizer::ProvisionalLabel& p) override;
  void close(const live::LiveCounters& c) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// `--monitor SPEC` of a live run: the server (setup.h's options and token), the sink for the
/// rig `source` runs with, the URL printed (`mode`: "live", "demo"). Throws BisectorError.
std::unique_ptr<LiveMonitor> start_live_monitor(const std::string& spec, const std::string& token_file,
                                                const std::string& source, const std::string& rig_path,
                                                const PipelineConfig& cfg, const std::string& mode);

}  // namespace bisector::monitor
