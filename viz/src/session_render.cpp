// Session preview rendering: painter's algorithm over bone capsules and object triangles,
// orthographic 3/4 view, one panel per chosen time, drawn on the canvas (canvas.h).
#include <bisector/viz/session_render.h>

#include <bisector/pipeline/frame_assembly.h>
#include <bisector/pipeline/object_model.h>
#include <bisector/result.h>
#include <bisector/rig.h>
#include <bisector/viz/canvas.h>

#include <fmt/format.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <limits>

namespace bisector::viz {
namespace {

using Eigen::Vector3d;

// The pipeline's frames, a missing reading holding its last pose for as long as it is missing
// (a preview shows where a sensor was last seen rather than leave its bone out).
std::vector<RigFrame> frames_of(const replay::Session& s) {
  LiveConfig hold;
  hold.hold_frames = std::numeric_limits<int>::max();
  return pipeline::assemble_frames(s.samples, s.rig, hold);
}

struct Item {
  double depth;
  int kind;                   // 0 bone, 1 triangle
  std::array<Vector3d, 3> p;  // screen x, y, depth
  double radius = 0;
  double shade = 1;
};

}  // namespace

void render_session_png(const replay::Session& s, const std::string& png_path,
                        const RenderOptions& opts) {
  if (Status st = drawing_available(); !st.ok())
    throw BisectorError(Error{st.error().message, png_path, {}, {}});
  const std::vector<RigFrame> frames = frames_of(s);
  if (frames.empty())
    throw BisectorError(Error{"session has no samples to draw", png_path, {}, {}});
  pipeline::TriangleMesh mesh;
  std::string label;
  if (s.rig.object)
    if (auto m = pipeline::load_mesh(resolve_mesh(s.rig), s.rig.object->mesh_scale))
      mesh = std::move(*m);
  // Times: given, or spread over the first annotation (with a little context), or the clip.
  std::vector<double> times = opts.times;
  double a0 = frames.front().time, a1 = frames.back().time;
  if (!s.annotations.empty()) {
    a0 = s.annotations.front().start;
    a1 = s.annotations.front().end;
    label = s.annotations.front().label;
  }
  if (times.empty()) {
    const int n = std::clamp(opts.frames, 1, 12);
    for (int i = 0; i < n; ++i)
      times.push_back(n == 1 ? 0.5 * (a0 + a1) : a0 + (a1 - a0) * i / (n - 1));
  }
  std::vector<const RigFrame*> chosen;
  for (double t : times) {
    auto it = std::lower_bound(frames.begin(), frames.end(), t,
                               [](const RigFrame& f, double x) { return f.time < x; });
    if (it == frames.end()) --it;
    chosen.push_back(&*it);
  }
  // View: from the subject's mean facing, turned by view_deg.
  Vector3d fwd = Vector3d::Zero();
  for (const RigFrame* f : chosen)
    fwd += f->bones[static_cast<int>(Bone::torso)].orientation * Vector3d::UnitZ();
  fwd.z() = 0;
  if (fwd.norm() < 1e-6) fwd = Vector3d::UnitX();
  fwd.normalize();
  const double a = opts.view_deg * M_PI / 180;
  const Vector3d hview = Eigen::AngleAxisd(a, Vector3d::UnitZ()) * fwd;  // towards the viewer
  const Vector3d right = Vector3d::UnitZ().cross(hview).normalized();
  const double el = 15 * M_PI / 180;  // looking slightly down
  const Vector3d view = std::cos(el) * hview + std::sin(el) * Vector3d::UnitZ();
  const Vector3d up = std::cos(el) * Vector3d::UnitZ() - std::sin(el) * hview;
  const Vector3d light = (view + Vector3d(0, 0, 0.8) + right * 0.3).normalized();
  auto project = [&](const Vector3d& p) { return Vector3d(p.dot(right), p.dot(up), p.dot(view)); };
  // One scale for all panels: the largest extent of any of them.
  double common_span = 1.0;
  for (const RigFrame* f : chosen) {
    double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
    auto add = [&](const Vector3d& w) {
      const Vector3d q = project(w);
      x0 = std::min(x0, q.x());
      x1 = std::max(x1, q.x());
      y0 = std::min(y0, q.y());
      y1 = std::max(y1, q.y());
    };
    for (int b = 0; b < kBoneCount; ++b) {
      add(f->bones[b].position);
      add(f->bones[b].apply(Vector3d(0, s.rig.bones[b].length, 0)));
    }
    if (f->object_valid)
      for (const auto& v : mesh.vertices) add(f->object.apply(v));
    common_span = std::max({common_span, x1 - x0 + 0.3, y1 - y0 + 0.3});
  }

  const int W = opts.panel_px, Hh = opts.panel_px;
  auto made = Canvas::create(W * static_cast<int>(chosen.size()), Hh);
  if (!made) throw BisectorError(Error{made.error().message, png_path, {}, {}});
  Canvas& canvas = *made;
  for (size_t k = 0; k < chosen.size(); ++k) {
    const RigFrame& f = *chosen[k];
    std::vector<Item> items;
    for (int b = 0; b < kBoneCount; ++b) {
      const BoneSpec& bs = s.rig.bones[b];
      const Pose& bp = f.bones[b];
      Item it;
      it.kind = 0;
      it.p[0] = project(bp.apply(Vector3d::Zero()));
      it.p[1] = project(bp.apply(Vector3d(0, bs.length, 0)));
      it.radius = bs.radius;
      it.depth = 0.5 * (it.p[0].z() + it.p[1].z());
      items.push_back(it);
    }
    if (f.object_valid)
      for (const Eigen::Vector3i& t : mesh.triangles) {
        Item it;
        it.kind = 1;
        std::array<Vector3d, 3> w;
        for (int i = 0; i < 3; ++i) {
          w[i] = f.object.apply(mesh.vertices[t[i]]);
          it.p[i] = project(w[i]);
        }
        const Vector3d n = (w[1] - w[0]).cross(w[2] - w[0]);
        if (n.norm() < 1e-12) continue;
        it.shade = 0.45 + 0.55 * std::abs(n.normalized().dot(light));
        it.depth = (it.p[0].z() + it.p[1].z() + it.p[2].z()) / 3;
        items.push_back(it);
      }
    // Fit: the body and object of this panel, centred.
    double xmin = 1e9, xmax = -1e9;
    for (const Item& it : items)
      for (int i = 0; i < (it.kind == 0 ? 2 : 3); ++i) {
        xmin = std::min(xmin, it.p[i].x() - it.radius);
        xmax = std::max(xmax, it.p[i].x() + it.radius);
      }
    const double span = common_span * 1.1;
    const double scale = W / span;
    const double cx = 0.5 * (xmin + xmax);
    // The floor under the pelvis sits at the same height in every panel.
    const double fy = project(Vector3d(f.bones[1].position.x(), f.bones[1].position.y(), 0)).y();
    auto at = [&](const Vector3d& q) {
      return Point{k * W + W / 2.0 + (q.x() - cx) * scale, Hh - 0.06 * Hh - (q.y() - fy) * scale};
    };
    const double floor_y = Hh - 0.06 * Hh;
    canvas.clip(k * W, 0, W, Hh);
    canvas.stroke(Path().move_to({double(k * W), floor_y}).line_to({double((k + 1) * W), floor_y}),
                  {{0.55, 0.55, 0.55}, 2});
    std::sort(items.begin(), items.end(),
              [](const Item& x, const Item& y) { return x.depth < y.depth; });
    for (const Item& it : items) {
      if (it.kind == 0) {
        const double w = 2 * it.radius * scale;
        const Path bone = Path().move_to(at(it.p[0])).line_to(at(it.p[1]));
        canvas.stroke(bone, {{0.15, 0.2, 0.35}, w + 2.5, true});
        canvas.stroke(bone, {{0.55, 0.68, 0.9}, w, true});
      } else {
        canvas.fill(Path::polygon({at(it.p[0]), at(it.p[1]), at(it.p[2])}),
                    {0.95 * it.shade, 0.55 * it.shade, 0.2 * it.shade}, 0.3);
      }
    }
    canvas.unclip();
    const bool inside = !s.annotations.empty() && f.time >= a0 && f.time <= a1;
    const std::string text =
        fmt::format("t = {:.2f} s  {}", f.time - frames.front().time,
                    inside ? label + " " + s.metadata.object : s.metadata.object);
    canvas.text({k * W + 8.0, 20}, text, {"sans-serif", 14}, {0.1, 0.1, 0.1});
    canvas.stroke(Path().move_to({(k + 1) * W - 0.5, 0}).line_to({(k + 1) * W - 0.5, double(Hh)}),
                  {{0.8, 0.8, 0.8}, 1});
  }
  if (Status st = canvas.write_png(png_path); !st.ok()) throw BisectorError(st.error());
}

}  // namespace bisector::viz
