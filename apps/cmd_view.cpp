// `bisector view`: the monitor page's viewer (a session) and review (a database's log) modes.
#include "commands.h"

#include <bisector/monitor/setup.h>
#include <bisector/monitor/viewer.h>

#include <chrono>
#include <csignal>
#include <thread>

namespace bisector::apps {
namespace {

volatile std::sig_atomic_t g_view_stop = 0;

struct ViewArgs {
  std::string session;
  std::string db;
  std::string config;
  std::string monitor = "127.0.0.1:0";
  std::string token_file;
  double seconds = 0;
};

void run_view(const ViewArgs& a) {
  monitor::ViewerOptions vo;
  vo.session = a.session;
  vo.db = a.db;
  if (a.config.empty()) {
    vo.cfg = default_pipeline_config();
  } else {
    auto c = load_pipeline_config(a.config);
    if (!c) throw BisectorError(c.error());
    vo.cfg = *c;
  }
  monitor::Viewer viewer(vo);
  bool generated = false;
  auto so = monitor::server_options(a.monitor, a.token_file, &generated);
  viewer.attach(so);
  monitor::Server server(std::move(so));
  viewer.started(server);
  monitor::announce(server, generated, viewer.mode());
  std::signal(SIGINT, [](int) { g_view_stop = 1; });
  std::signal(SIGTERM, [](int) { g_view_stop = 1; });
  const auto t0 = std::chrono::steady_clock::now();
  while (!g_view_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (a.seconds > 0 && std::chrono::steady_clock::now() - t0 > std::chrono::duration<double>(a.seconds)) break;
  }
  viewer.shutdown();
  server.stop();
}

}  // namespace

void register_view(CLI::App& app) {
  auto a = std::make_shared<ViewArgs>();
  auto* cmd = app.add_subcommand(
      "view",
      "Open the monitor page on a session or a database (docs/monitor.md).\n"
      "  bisector view SESSION.bsn [--db DB]: play it, see its labelled segments (and, with a\n"
      "    database, the events recognised in it), the IBS of any frame; label a range (the\n"
      "    append-only path of `bisector annotate`).\n"
      "  bisector view --db DB: review the interaction log; play each logged interaction from\n"
      "    its recording, promote it with a class (as `bisector db promote`) or reject it\n"
      "    with a reason (as `bisector db reject`).\n"
      "Runs until Ctrl-C.");
  cmd->add_option("SESSION", a->session, "The session file (viewer mode)");
  cmd->add_option("--db", a->db, "The database: review its log, or (with SESSION) recognise the session against it");
  cmd->add_option("--config", a->config, "Pipeline config TOML (default: config/pipeline/default.toml)");
  cmd->add_option("--monitor", a->monitor, "Serve the page on [ADDR:]PORT (port 0: any free one, printed)")->capture_default_str();
  cmd->add_option("--monitor-token-file", a->token_file, "The token (see `bisector live --help`)");
  cmd->add_option("--seconds", a->seconds, "Stop after this many seconds (default: until Ctrl-C)");
  cmd->callback([a] {
    if (a->session.empty() && a->db.empty()) throw BisectorError("view: give a SESSION file, or --db DB to review its log");
    run_view(*a);
  });
}

}  // namespace bisector::apps
