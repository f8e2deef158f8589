// `bisector view`: the back ends of the page's viewer mode (one session: its frames, its
// labelled segments and recognised events, the IBS of any frame, labelling a range) and review
// mode (the database's interaction log: play each logged interaction from its recording,
// promote or reject it). Both answer the page's /api/ requests (server.h) and validate every one.
#pragma once

#include <bisector/monitor/server.h>
#include <bisector/pipeline_config.h>

#include <memory>
#include <string>

namespace bisector::monitor {

struct ViewerOptions {
  std::string session;        ///< viewer mode: the session file (empty: review mode)
  std::string db;             ///< viewer: recognise the session against it; review: its log
  PipelineConfig cfg;
  double frame_rate = 30.0;   ///< poses per second the page plays
};

/// Loads the session (or opens the database) at construction; throws BisectorError naming
/// the file. In viewer mode with a database, the session is recognised on a thread of its own
/// and the events are sent to the page when they are ready.
class Viewer {
 public:
  explicit Viewer(ViewerOptions opts);
  ~Viewer();
  /// The server's hooks: hello and, when ready, the events; the /api/ requests.
  void attach(ServerOptions& so);
  /// After the server started (events are published through it).
  void started(Server& s);
  std::string mode() const;  ///< "viewer" or "review"
  /// Stops the recognition (if still running) and joins it; call before the server goes.
  void shutdown();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bisector::monitor
