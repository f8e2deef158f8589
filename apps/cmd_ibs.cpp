// `bisector ibs SESSION:FRAME --out DIR`: the IBS of one recorded frame, for people to look
// at — a PLY (MeshLab/Blender), a PNG from a fixed camera (as the paper's Fig. 4) and the
// feature as JSON (viz/ibs_export.h, viz/ibs_render.h).
#include "cli_common.h"
#include "commands.h"

#include <bisector/pipeline/feature.h>
#include <bisector/pipeline/frame_assembly.h>
#include <bisector/replay/session.h>
#include <bisector/viz/canvas.h>
#include <bisector/viz/ibs_export.h>
#include <bisector/viz/ibs_render.h>

#include <filesystem>
#include <iostream>

namespace bisector::apps {

void register_ibs(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "ibs", "Compute the Interaction Bisector Surface of one recorded frame and write it out "
             "as ibs.ply (MeshLab/Blender), ibs.png (a fixed-camera drawing) and feature.json.");
  auto spec = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto level = std::make_shared<int>(3);
  auto config = std::make_shared<std::string>();
  auto no_png = std::make_shared<bool>(false);
  cmd->add_option("SESSION:FRAME", *spec,
                  "The session file and the frame number (0 = first assembled frame), e.g. "
                  "clip.bsn:120")
      ->required();
  cmd->add_option("--level", *level,
                  "Body hierarchy level whose regions colour the IBS: 1 = upper/lower body (2), "
                  "2 = head/torso/limbs (6), 3 = bones (14), 4 = front/back halves (28), "
                  "5 = 38 regions")
      ->check(CLI::Range(1, 5))
      ->capture_default_str();
  cmd->add_option("--out", *out, "Directory to write ibs.ply, ibs.png and feature.json into")
      ->required();
  cmd->add_option("--config", *config,
                  "Pipeline configuration TOML (default: the bundled config/pipeline/default.toml)");
  cmd->add_flag("--no-png", *no_png, "Write ibs.ply and feature.json only (no drawing; a bisector "
                                     "built without Cairo can do no more)");
  cmd->callback([=] {
    if (!*no_png)
      if (Status st = viz::drawing_available(); !st.ok())
        throw BisectorError(st.error().message + " (--no-png writes ibs.ply and feature.json alone)");
    const size_t colon = spec->rfind(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == spec->size())
      throw BisectorError("expected SESSION:FRAME, e.g. clip.bsn:120, got '" + *spec + "'");
    const std::string path = spec->substr(0, colon);
    long frame_no = -1;
    try {
      size_t used = 0;
      frame_no = std::stol(spec->substr(colon + 1), &used);
      if (used != spec->size() - colon - 1) frame_no = -1;
    } catch (const std::exception&) {
    }
    if (frame_no < 0) throw BisectorError("frame number must be a non-negative integer in '" + *spec + "'");
    PipelineConfig cfg = config_or_default(*config);
    auto rs = replay::read_session(path);
    if (!rs) throw BisectorError(rs.error());
    if (rs->damage)
      std::cerr << "bisector: warning: " << path << ": damaged at byte " << rs->damage->offset
                << " (" << rs->damage->reason << "); using the frames before it\n";
    const auto frames = pipeline::assemble_frames(rs->session.samples, rs->session.rig, cfg.live);
    if (frame_no >= static_cast<long>(frames.size()))
      throw BisectorError(Error{"frame " + std::to_string(frame_no) + " does not exist (the session has " +
                                    std::to_string(frames.size()) + " frames)",
                                path, {}, {}});
    const RigFrame& frame = frames[frame_no];
    pipeline::FeatureEngine engine(rs->session.rig, cfg);
    const pipeline::FrameIbs a = engine.analyse(frame);
    std::filesystem::create_directories(*out);
    const int lv = *level - 1;
    for (const Status& st : {viz::write_ibs_ply(*out + "/ibs.ply", a, engine.body(), lv),
                             viz::write_feature_json(*out + "/feature.json", a.feature),
                             *no_png ? Status{} : viz::write_ibs_png(*out + "/ibs.png", a, engine.body(),
                                                                     engine.object(), frame, lv)})
      if (!st.ok()) throw BisectorError(st.error());
    std::cout << "frame " << frame_no << " (t = " << frame.time << " s): "
              << (a.feature.valid ? "valid" : "invalid: " + a.feature.invalid_reason) << ", "
              << a.ibs.ridges.size() << " ridges, area " << a.feature.ibs.area << " m^2\n"
              << "wrote " << *out << (*no_png ? "/ibs.ply, feature.json\n" : "/ibs.ply, ibs.png, feature.json\n");
  });
}

}  // namespace bisector::apps
