// Preview pictures of sessions: a few frames side by side, body cylinders as shaded capsules
// and the object mesh as shaded triangles, orthographic, with time and label (Cairo PNG).
#pragma once

#include <bisector/replay/session.h>

#include <string>
#include <vector>

namespace bisector::replay {

struct RenderOptions {
  std::vector<double> times;  ///< s of recording time to draw (empty: `frames` evenly spread)
  int frames = 4;             ///< panels when `times` is empty (over the first annotation, or
                              ///< the whole session if it has none)
  int panel_px = 360;         ///< panel width and height in pixels
  double view_deg = 60.0;     ///< view direction, degrees from the subject's mean facing
};

/// Draws `s` into `png_path`. The body comes from the sensor readings through the rig's
/// offsets (missing readings keep the last pose); the object mesh from the rig's object
/// (OBJ file, resolved like the pipeline does). Throws BisectorError if the session has no
/// samples or the PNG cannot be written.
void render_session_png(const Session& s, const std::string& png_path, const RenderOptions& opts);

}  // namespace bisector::replay
