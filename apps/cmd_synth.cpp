// `bisector synth`: the synthetic labelled dataset (or long continuous sessions), with
// optional preview pictures.
#include "commands.h"

#include <bisector/result.h>
#include <bisector/synth/generator.h>
#include <bisector/synth/objects.h>
#include <bisector/viz/canvas.h>
#include <bisector/viz/session_render.h>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <set>

#include <fmt/format.h>

namespace bisector::apps {

void register_synth(CLI::App& app) {
  struct Opts {
    std::string out, preview, meshes, object;
    uint64_t seed = 1;
    int clips = 185, sessions = 1, interactions = 6, threads = 2;
    double rate = 120.0;
    bool continuous = false;
    bool no_shape = false, no_sensor = false, side_carry = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* cmd = app.add_subcommand(
      "synth",
      "Generate a synthetic labelled interaction dataset like the paper's: 185 clips (Table 1's "
      "objects; 39 pick up, 33 put down, 34 hold, 18 step over, 61 others), one session file "
      "per clip with its labelled segment as an annotation, plus manifest.tsv/manifest.json. "
      "The same seed gives the same bytes.");
  cmd->add_option("--out", o->out, "Directory to write the sessions and manifest into")->required();
  cmd->add_option("--seed", o->seed, "Random seed (subjects, motion parameters, sensor noise)")
      ->capture_default_str();
  cmd->add_option("--clips", o->clips,
                  "Number of clips: 185 is the paper's make-up; fewer take an evenly spread "
                  "subset, more repeat it with new parameters")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--rate", o->rate, "Sensor frame rate in Hz")->capture_default_str()->check(CLI::Range(1.0, 1000.0));
  cmd->add_option("--threads", o->threads, "Worker threads (the output does not depend on it)")
      ->capture_default_str()
      ->check(CLI::Range(1, 16));
  cmd->add_flag("--continuous", o->continuous,
                "Instead of clips, write long sessions chaining several interactions with one "
                "object (idle standing and walking between them); the true segments are the "
                "session's annotations and are listed in continuous.tsv");
  cmd->add_option("--sessions", o->sessions, "With --continuous: number of sessions")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--interactions", o->interactions, "With --continuous: interactions per session")
      ->capture_default_str()
      ->check(CLI::Range(1, 200));
  cmd->add_option("--object", o->object,
                  "With --continuous: the object of every session (large_bin, small_bin, box, "
                  "chair, table, broom, tube, hula_hoop, pistol, rifle, ball, book, cup, hat); "
                  "default: a different one per session");
  cmd->add_flag("--no-shape-variation", o->no_shape,
                "Every subject with the default rig's proportions, only scaled to its height (the "
                "generator before issue 13); by default each subject's torso, arm and leg lengths "
                "vary by N(1, 0.04) and their girths by N(1, 0.08)");
  cmd->add_flag("--no-sensor-variation", o->no_sensor,
                "No sensor slip (8 mm / 2 deg per axis off the calibrated offsets), no distortion "
                "growing with range beyond 1 m from the transmitter (4 mm / 0.5 deg per m^2), no "
                "host-time jitter (0.5 ms): only noise, dropouts and distortion episodes");
  cmd->add_flag("--side-carry", o->side_carry,
                "Bins are also picked up, carried and put down at the side in one hand, like a "
                "toolbox (the real one-handed carry of CMU 143_10); off by default (measured in "
                "docs/real-motion.md)");
  cmd->add_option("--preview", o->preview,
                  "Also draw PNG previews into this directory: the first clip of every class "
                  "(or every continuous session), a few frames side by side");
  cmd->add_option("--write-meshes", o->meshes,
                  "Only write the 14 object meshes (OBJ) into this directory and exit");
  cmd->callback([o] {
    namespace fs = std::filesystem;
    using namespace bisector::replay;
    if (!o->preview.empty())
      if (Status st = viz::drawing_available(); !st.ok()) throw BisectorError("--preview: " + st.error().message);
    if (!o->meshes.empty()) {
      for (const auto& p : synth::write_object_meshes(o->meshes)) std::cout << p << "\n";
      return;
    }
    const auto t0 = std::chrono::steady_clock::now();
    if (o->continuous) {
      synth::ContinuousOptions co;
      co.seed = o->seed;
      co.sessions = o->sessions;
      co.interactions = o->interactions;
      co.rate = o->rate;
      co.object = o->object;
      co.variation = {!o->no_shape, !o->no_sensor, o->side_carry};
      const auto paths = synth::generate_continuous(o->out, co);
      for (const auto& p : paths) std::cout << p << "\n";
      if (!o->preview.empty()) {
        fs::create_directories(o->preview);
        for (const auto& p : paths) {
          auto rs = read_session(p);
          if (!rs.ok()) throw BisectorError(rs.error());
          viz::RenderOptions ro;
          ro.frames = 6;
          viz::render_session_png(rs->session, (fs::path(o->preview) / (fs::path(p).stem().string() + ".png")).string(), ro);
        }
      }
      return;
    }
    synth::DatasetOptions dopt;
    dopt.seed = o->seed;
    dopt.clips = o->clips;
    dopt.rate = o->rate;
    dopt.threads = o->threads;
    dopt.variation = {!o->no_shape, !o->no_sensor, o->side_carry};
    int last = -1;
    const auto rep = synth::generate_dataset(o->out, dopt, [&](int done, int total) {
      if (done / 20 != last / 20 || done == total) {
        std::cerr << fmt::format("\r{} / {} clips", done, total) << std::flush;
        last = done;
      }
    });
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cerr << "\n";
    std::cout << fmt::format("wrote {} clips ({:.1f} s of sessions, {:.1f} MB) to {} in {:.1f} s\n",
                             rep.rows.size(), rep.session_seconds, rep.bytes / 1e6, o->out, wall);
    if (!o->preview.empty()) {
      fs::create_directories(o->preview);
      std::set<std::string> done;
      for (const auto& r : rep.rows) {
        const std::string cls(synth::class_label(r.spec.cls));
        if (!done.insert(cls).second) continue;
        auto rs = read_session((fs::path(o->out) / r.file).string());
        if (!rs.ok()) throw BisectorError(rs.error());
        const std::string png = (fs::path(o->preview) / (r.spec.id + ".png")).string();
        viz::render_session_png(rs->session, png, viz::RenderOptions{});
        std::cout << png << "\n";
      }
    }
  });
}

}  // namespace bisector::apps
