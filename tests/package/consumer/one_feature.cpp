// One frame's IBS feature with the installed bisector libraries: `one_feature SESSION [N]`
// prints the frame's validity, its IBS size and the level-1 weights (upper/lower body).
#include <bisector/data_dir.h>
#include <bisector/pipeline/feature.h>
#include <bisector/pipeline/frame_assembly.h>
#include <bisector/replay/session.h>
#include <bisector/version.h>

#include <cstdio>
#include <cstdlib>
#include <exception>

int main(int argc, char** argv) {
  using namespace bisector;
  if (argc < 2) {
    std::fprintf(stderr, "usage: one_feature SESSION [FRAME]\n");
    return 2;
  }
  try {
    auto rs = replay::read_session(argv[1]);
    if (!rs) throw BisectorError(rs.error());
    const PipelineConfig cfg = default_pipeline_config();
    const auto frames = pipeline::assemble_frames(rs->session.samples, rs->session.rig, cfg.live);
    const size_t n = argc > 2 ? std::strtoul(argv[2], nullptr, 10) : frames.size() / 2;
    if (n >= frames.size()) throw BisectorError("no frame " + std::to_string(n));
    const pipeline::FeatureEngine engine(rs->session.rig, cfg);
    const pipeline::FrameFeature f = engine.compute(frames[n]);
    std::printf("bisector %s, data %s (%s)\n", std::string(kVersion).c_str(),
                find_data_dir().path.c_str(), find_data_dir().origin.c_str());
    std::printf("frame %zu: %s, %d ridges, area %.4f m^2, V1 = [%.4f %.4f]\n", n,
                f.valid ? "valid" : ("invalid: " + f.invalid_reason).c_str(), f.ibs.ridges,
                f.ibs.area, f.valid ? f.V[0][0] : 0.0f, f.valid ? f.V[0][1] : 0.0f);
    return f.valid ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "one_feature: error: %s\n", e.what());
    return 1;
  }
}
