// Preview pictures of sessions: a few frames side by side, body cylinders as shaded capsules
// and the object mesh as shaded triangles, orthographic, with time and label (PNG).
#pragma once

#include <bisector/replay/session.h>

#include <string>
#include <vector>

namespace bisector::viz {

struct RenderOptions {
  std::vector<double> times;  ///< s of recording time to draw (empty: `frames` evenly spread)
  int frames = 4;             ///< panels when `times` is empty (over the first annotation, or
                              ///< the whole session if it has none)
  int panel_px = 360;         ///< panel width and height in pixels
  double view_deg = 60.0;     ///< view direction, degrees from the subject's mean facing
};

/// Draws `s` into `png_path`. The body comes from the pipeline's frame assembly (missing
/// readings keep the last pose); the object mesh from the rig's object (resolved and loaded
/// like the pipeline does; an object whose mesh cannot be read is left out). Throws
/// BisectorError if the session has no samples, the PNG cannot be written, or this build
/// cannot draw (no Cairo).
void render_session_png(const replay::Session& s, const std::string& png_path,
                        const RenderOptions& opts);

}  // namespace bisector::viz
