// The IBS picture: polygons of the bone cylinders, the object mesh and the IBS, projected by a
// fixed camera, sorted far to near and drawn on the canvas (canvas.h).
#include <bisector/viz/ibs_render.h>

#include <bisector/viz/canvas.h>
#include <bisector/viz/ibs_export.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace bisector::viz {

Camera Camera::framing(const Eigen::Vector3d& scene_min, const Eigen::Vector3d& scene_max, int w,
                       int h) {
  Camera cam;
  cam.centre = 0.5 * (scene_min + scene_max);
  const double radius = std::max(0.5 * (scene_max - scene_min).norm(), 0.3);
  cam.fwd = Eigen::Vector3d(-0.75, 0.55, -0.35).normalized();
  cam.eye = cam.centre - 3.2 * radius * cam.fwd;
  cam.right = cam.fwd.cross(Eigen::Vector3d::UnitZ()).normalized();
  cam.up = cam.right.cross(cam.fwd);
  cam.scale = 0.42 * w * 3.2;
  cam.w = w;
  cam.h = h;
  return cam;
}

Eigen::Vector3d Camera::project(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d d = p - eye;
  const double z = d.dot(fwd);
  return {w / 2.0 + scale * d.dot(right) / z, h / 2.0 - scale * d.dot(up) / z, z};
}

Status write_ibs_png(const std::string& path, const pipeline::FrameIbs& a,
                     const pipeline::BodyModel& body, const pipeline::ObjectModel* object,
                     const RigFrame& frame, int level) {
  const int w = 1000, h = 1000;
  auto made = Canvas::create(w, h, {1, 1, 1}, /*alpha=*/true);
  if (!made) return Error{made.error().message, path, {}, {}};
  const Camera cam = Camera::framing(a.scene_min, a.scene_max, w, h);
  struct Poly {
    std::vector<Point> pts;
    double depth;
    Colour colour;
  };
  std::vector<Poly> polys;
  const Eigen::Vector3d light = Eigen::Vector3d(0.3, -0.4, 0.85).normalized();
  auto add = [&](const std::vector<Eigen::Vector3d>& world, Eigen::Vector3d n, double r, double g,
                 double b, double alpha) {
    Poly p;
    double depth = 0;
    for (const auto& q : world) {
      const Eigen::Vector3d s = cam.project(q);
      p.pts.push_back({s.x(), s.y()});
      depth += s.z();
    }
    p.depth = depth / world.size();
    if (n.dot(cam.fwd) > 0) n = -n;
    const double shade = 0.45 + 0.55 * std::abs(n.dot(light));
    p.colour = {r * shade, g * shade, b * shade, alpha};
    polys.push_back(std::move(p));
  };
  // Body: the bone cylinders as quads, radius and length from the samples of each bone.
  const auto& pts = body.local_points();
  for (int bi = 0; bi < kBoneCount; ++bi) {
    const Pose& pose = frame.bones[bi];
    const size_t k0 = body.bone_begin(static_cast<Bone>(bi)),
                 k1 = body.bone_end(static_cast<Bone>(bi));
    double rad = 0, len = 0;
    for (size_t k = k0; k < k1; ++k) {
      rad = std::max(rad, std::hypot(pts[k].x(), pts[k].z()));
      len = std::max(len, pts[k].y());
    }
    len *= 1.05;
    const int seg = 16;
    for (int s = 0; s < seg; ++s) {
      const double a0 = 2 * M_PI * s / seg, a1 = 2 * M_PI * (s + 1) / seg;
      auto at = [&](double ang, double y) {
        return pose.apply(Eigen::Vector3d(rad * std::sin(ang), y, rad * std::cos(ang)));
      };
      const Eigen::Vector3d n = pose.orientation * Eigen::Vector3d(std::sin(0.5 * (a0 + a1)), 0,
                                                                   std::cos(0.5 * (a0 + a1)));
      add({at(a0, 0), at(a1, 0), at(a1, len), at(a0, len)}, n, 0.78, 0.76, 0.72, 1.0);
    }
  }
  if (object) {
    for (const auto& t : object->mesh().triangles) {
      std::vector<Eigen::Vector3d> tri;
      for (int i = 0; i < 3; ++i) tri.push_back(frame.object.apply(object->mesh().vertices[t[i]]));
      const Eigen::Vector3d n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalized();
      add(tri, n, 0.35, 0.5, 0.85, 1.0);
    }
  }
  for (size_t k = 0; k < a.ibs.ridges.size(); ++k) {
    const auto& r = a.ibs.ridges[k];
    if (!(a.weights[k] > 0)) continue;  // draw the part of the IBS that weighs
    std::vector<Eigen::Vector3d> poly;
    for (int i = 0; i < r.count; ++i) poly.push_back(a.ibs.vertices[a.ibs.polygon[r.first + i]]);
    const Rgb8 c = region_colour(body.label(level, a.site_sample[r.body_site]));
    add(poly, r.normal, c[0] / 255.0, c[1] / 255.0, c[2] / 255.0, 0.85);
  }
  std::sort(polys.begin(), polys.end(),
            [](const Poly& x, const Poly& y) { return x.depth > y.depth; });
  Canvas& canvas = *made;
  for (const Poly& p : polys) canvas.fill(Path::polygon(p.pts), p.colour, 0.6);
  std::ostringstream title;
  title << "IBS, frame " << frame.frame_no << ", regions at level " << level + 1 << " ("
        << pipeline::kLevelSizes[level] << "), " << a.ibs.ridges.size() << " ridges";
  canvas.text({20, 30}, title.str(), {"sans-serif", 18}, {0.1, 0.1, 0.1});
  return canvas.write_png(path);
}

}  // namespace bisector::viz
