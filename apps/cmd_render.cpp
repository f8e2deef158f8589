// `bisector render`: preview pictures of a session (body and object, a few frames).
#include "commands.h"

#include <bisector/replay/session.h>
#include <bisector/result.h>
#include <bisector/viz/session_render.h>

#include <sstream>

namespace bisector::apps {

void register_render(CLI::App& app) {
  struct Opts {
    std::string session, out, times;
    int frames = 4, size = 360;
    double view = 60.0;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* cmd = app.add_subcommand(
      "render",
      "Draw frames of a session as a PNG: body cylinders and the object mesh, orthographic, "
      "a few panels side by side with the time and the label");
  cmd->add_option("session", o->session, "Session file")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--out", o->out, "PNG file to write")->required();
  auto* fr = cmd->add_option("--frames", o->frames,
                             "Number of panels, evenly over the first labelled segment (or the "
                             "whole session)")
                 ->capture_default_str()
                 ->check(CLI::Range(1, 12));
  cmd->add_option("--times", o->times, "Comma-separated times in seconds from the start, e.g. 0.5,1.2,2")
      ->excludes(fr);
  cmd->add_option("--size", o->size, "Panel size in pixels")->capture_default_str()->check(CLI::Range(64, 2048));
  cmd->add_option("--view", o->view, "View direction, degrees from the subject's facing")->capture_default_str();
  cmd->callback([o] {
    auto rs = replay::read_session(o->session);
    if (!rs.ok()) throw BisectorError(rs.error());
    viz::RenderOptions ro;
    ro.frames = o->frames;
    ro.panel_px = o->size;
    ro.view_deg = o->view;
    if (!o->times.empty()) {
      const double t0 = replay::session_start(rs->session);
      std::stringstream ss(o->times);
      std::string tok;
      while (std::getline(ss, tok, ',')) {
        try {
          ro.times.push_back(t0 + std::stod(tok));
        } catch (const std::exception&) {
          throw BisectorError("--times: '" + tok + "' is not a number of seconds");
        }
      }
    }
    viz::render_session_png(rs->session, o->out, ro);
  });
}

}  // namespace bisector::apps
