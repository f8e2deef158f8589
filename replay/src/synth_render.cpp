// Session preview rendering with Cairo: painter's algorithm over bone capsules and object
// triangles, orthographic 3/4 view, one panel per chosen time.
#include <bisector/replay/synth_render.h>

#include <bisector/result.h>
#include <bisector/rig.h>

#include <cairo.h>
#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>

namespace bisector::replay {
namespace {

using Eigen::Vector3d;

struct Mesh {
  std::vector<Vector3d> v;
  std::vector<std::array<int, 3>> f;
};

// Our object meshes are plain OBJ (v / f lines); this reads those and skips the rest.
Mesh load_obj(const std::string& path, double scale) {
  Mesh m;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "v") {
      double x, y, z;
      if (ls >> x >> y >> z) m.v.push_back(Vector3d(x, y, z) * scale);
    } else if (tag == "f") {
      std::vector<int> idx;
      std::string tok;
      while (ls >> tok) idx.push_back(std::stoi(tok.substr(0, tok.find('/'))) - 1);
      for (size_t i = 2; i < idx.size(); ++i) m.f.push_back({idx[0], idx[i - 1], idx[i]});
    }
  }
  for (auto& t : m.f)
    for (int i : t)
      if (i < 0 || i >= static_cast<int>(m.v.size())) return Mesh{};
  return m;
}

struct Frame {
  double time = 0;
  std::array<Pose, kBoneCount> bones{};
  Pose object;
  bool has_object = false;
};

std::vector<Frame> frames_of(const Session& s) {
  const RigConfig& rig = s.rig;
  std::vector<Frame> out;
  Frame cur;
  std::array<bool, kBoneCount> seen{};
  uint64_t fno = UINT64_MAX;
  for (const SensorSample& smp : s.samples) {
    if (smp.frame_no != fno) {
      if (fno != UINT64_MAX) out.push_back(cur);
      fno = smp.frame_no;
      cur.time = smp.host_time;
    }
    if (smp.status == SensorStatus::missing || smp.status == SensorStatus::invalid) continue;
    const Pose sp{smp.position, smp.orientation};
    if (auto b = rig.bone_for_sensor(smp.sensor_id)) {
      cur.bones[static_cast<int>(*b)] = bone_pose_from(sp, rig.bone(*b).sensor_in_bone);
      seen[static_cast<int>(*b)] = true;
    } else if (const ObjectSensor* os = rig.object_sensor(smp.sensor_id)) {
      cur.object = sp * os->sensor_in_object.inverse();
      cur.has_object = true;
    }
  }
  if (fno != UINT64_MAX) out.push_back(cur);
  return out;
}

struct Item {
  double depth;
  int kind;  // 0 bone, 1 triangle
  std::array<Vector3d, 3> p;  // screen x, y, depth
  double radius = 0;
  double shade = 1;
};

}  // namespace

void render_session_png(const Session& s, const std::string& png_path, const RenderOptions& opts) {
  const std::vector<Frame> frames = frames_of(s);
  if (frames.empty()) throw BisectorError(Error{"session has no samples to draw", png_path, {}, {}});
  Mesh mesh;
  std::string label;
  if (s.rig.object) mesh = load_obj(resolve_mesh(s.rig), s.rig.object->mesh_scale);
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
    for (int i = 0; i < n; ++i) times.push_back(n == 1 ? 0.5 * (a0 + a1) : a0 + (a1 - a0) * i / (n - 1));
  }
  std::vector<const Frame*> chosen;
  for (double t : times) {
    auto it = std::lower_bound(frames.begin(), frames.end(), t,
                               [](const Frame& f, double x) { return f.time < x; });
    if (it == frames.end()) --it;
    chosen.push_back(&*it);
  }
  // View: from the subject's mean facing, turned by view_deg.
  Vector3d fwd = Vector3d::Zero();
  for (const Frame* f : chosen) fwd += f->bones[static_cast<int>(Bone::torso)].orientation * Vector3d::UnitZ();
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
  for (const Frame* f : chosen) {
    double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
    auto add = [&](const Vector3d& w) {
      const Vector3d q = project(w);
      x0 = std::min(x0, q.x()); x1 = std::max(x1, q.x()); y0 = std::min(y0, q.y()); y1 = std::max(y1, q.y());
    };
    for (int b = 0; b < kBoneCount; ++b) {
      add(f->bones[b].position);
      add(f->bones[b].apply(Vector3d(0, s.rig.bones[b].length, 0)));
    }
    if (f->has_object)
      for (const auto& v : mesh.v) add(f->object.apply(v));
    common_span = std::max({common_span, x1 - x0 + 0.3, y1 - y0 + 0.3});
  }

  const int W = opts.panel_px, Hh = opts.panel_px;
  cairo_surface_t* surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W * static_cast<int>(chosen.size()), Hh);
  cairo_t* cr = cairo_create(surf);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  for (size_t k = 0; k < chosen.size(); ++k) {
    const Frame& f = *chosen[k];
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
    if (f.has_object)
      for (const auto& t : mesh.f) {
        Item it;
        it.kind = 1;
        std::array<Vector3d, 3> w;
        for (int i = 0; i < 3; ++i) {
          w[i] = f.object.apply(mesh.v[t[i]]);
          it.p[i] = project(w[i]);
        }
        const Vector3d n = (w[1] - w[0]).cross(w[2] - w[0]);
        if (n.norm() < 1e-12) continue;
        it.shade = 0.45 + 0.55 * std::abs(n.normalized().dot(light));
        it.depth = (it.p[0].z() + it.p[1].z() + it.p[2].z()) / 3;
        items.push_back(it);
      }
    // Fit: the body and object of this panel, floor included, centred.
    double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
    for (const Item& it : items)
      for (int i = 0; i < (it.kind == 0 ? 2 : 3); ++i) {
        xmin = std::min(xmin, it.p[i].x() - it.radius);
        xmax = std::max(xmax, it.p[i].x() + it.radius);
        ymax = std::max(ymax, it.p[i].y() + it.radius);
        ymin = std::min(ymin, it.p[i].y() - it.radius);
      }
    const double span = common_span * 1.1;
    const double scale = W / span;
    const double cx = 0.5 * (xmin + xmax);
    // The floor under the pelvis sits at the same height in every panel.
    const double fy = project(Vector3d(f.bones[1].position.x(), f.bones[1].position.y(), 0)).y();
    (void)ymin;
    (void)ymax;
    auto sx = [&](double x) { return k * W + W / 2.0 + (x - cx) * scale; };
    auto sy = [&](double y) { return Hh - 0.06 * Hh - (y - fy) * scale; };
    cairo_save(cr);
    cairo_rectangle(cr, k * W, 0, W, Hh);
    cairo_clip(cr);
    // Floor.
    cairo_set_source_rgb(cr, 0.55, 0.55, 0.55);
    cairo_set_line_width(cr, 2);
    cairo_move_to(cr, k * W, sy(fy));
    cairo_line_to(cr, (k + 1) * W, sy(fy));
    cairo_stroke(cr);
    std::sort(items.begin(), items.end(), [](const Item& x, const Item& y) { return x.depth < y.depth; });
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    for (const Item& it : items) {
      if (it.kind == 0) {
        const double w = 2 * it.radius * scale;
        cairo_move_to(cr, sx(it.p[0].x()), sy(it.p[0].y()));
        cairo_line_to(cr, sx(it.p[1].x()), sy(it.p[1].y()));
        cairo_set_source_rgb(cr, 0.15, 0.2, 0.35);
        cairo_set_line_width(cr, w + 2.5);
        cairo_stroke_preserve(cr);
        cairo_set_source_rgb(cr, 0.55, 0.68, 0.9);
        cairo_set_line_width(cr, w);
        cairo_stroke(cr);
      } else {
        cairo_move_to(cr, sx(it.p[0].x()), sy(it.p[0].y()));
        cairo_line_to(cr, sx(it.p[1].x()), sy(it.p[1].y()));
        cairo_line_to(cr, sx(it.p[2].x()), sy(it.p[2].y()));
        cairo_close_path(cr);
        cairo_set_source_rgb(cr, 0.95 * it.shade, 0.55 * it.shade, 0.2 * it.shade);
        cairo_fill_preserve(cr);
        cairo_set_line_width(cr, 0.3);
        cairo_stroke(cr);
      }
    }
    cairo_restore(cr);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 14);
    const bool inside = !s.annotations.empty() && f.time >= a0 && f.time <= a1;
    const std::string text = fmt::format("t = {:.2f} s  {}", f.time - frames.front().time,
                                         inside ? label + " " + s.metadata.object : s.metadata.object);
    cairo_move_to(cr, k * W + 8, 20);
    cairo_show_text(cr, text.c_str());
    cairo_set_source_rgb(cr, 0.8, 0.8, 0.8);
    cairo_set_line_width(cr, 1);
    cairo_move_to(cr, (k + 1) * W - 0.5, 0);
    cairo_line_to(cr, (k + 1) * W - 0.5, Hh);
    cairo_stroke(cr);
  }
  cairo_destroy(cr);
  const cairo_status_t st = cairo_surface_write_to_png(surf, png_path.c_str());
  cairo_surface_destroy(surf);
  if (st != CAIRO_STATUS_SUCCESS)
    throw BisectorError(Error{std::string("cannot write PNG: ") + cairo_status_to_string(st), png_path, {}, {}});
}

}  // namespace bisector::replay
