// `bisector ibs SESSION:FRAME --out DIR`: the IBS of one recorded frame, for people to look
// at — a PLY (MeshLab/Blender), a PNG drawn with Cairo from a fixed camera (as the paper's
// Fig. 4) and the feature as JSON.
#include "cli_common.h"
#include "commands.h"

#include <bisector/pipeline/feature.h>
#include <bisector/pipeline/frame_assembly.h>
#include <bisector/replay/session.h>

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace bisector::apps {
namespace {

using Rgb = std::array<uint8_t, 3>;

// Distinct colours for up to 38 regions (golden-ratio hues).
Rgb region_colour(int label) {
  const double h = std::fmod(0.11 + 0.618034 * label, 1.0) * 6.0;
  const double s = label % 2 ? 0.65 : 0.9, v = label % 3 == 2 ? 0.75 : 0.95;
  const int i = static_cast<int>(h);
  const double f = h - i, p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r, g, b;
  switch (i % 6) {
    case 0: r = v, g = t, b = p; break;
    case 1: r = q, g = v, b = p; break;
    case 2: r = p, g = v, b = t; break;
    case 3: r = p, g = q, b = v; break;
    case 4: r = t, g = p, b = v; break;
    default: r = v, g = p, b = q; break;
  }
  return {static_cast<uint8_t>(255 * r), static_cast<uint8_t>(255 * g), static_cast<uint8_t>(255 * b)};
}

void write_ply(const std::string& path, const pipeline::FrameIbs& a, const pipeline::BodyModel& body,
               int level) {
  std::ofstream os(path);
  if (!os) throw BisectorError(Error{"cannot write", path, {}, {}});
  const size_t nv = a.body_world.size() + a.object_world.size() + a.ibs.vertices.size();
  os << "ply\nformat ascii 1.0\ncomment bisector ibs: body samples (grey), object samples "
        "(blue), IBS faces coloured by body region at level "
     << level << "\n";
  os << "element vertex " << nv << "\nproperty float x\nproperty float y\nproperty float z\n"
     << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  os << "element face " << a.ibs.ridges.size() << "\nproperty list uchar int vertex_indices\n"
     << "property uchar red\nproperty uchar green\nproperty uchar blue\n"
     << "property float weight\nproperty int region\nend_header\n";
  os << std::setprecision(7);
  for (const auto& p : a.body_world) os << p.x() << ' ' << p.y() << ' ' << p.z() << " 170 170 170\n";
  for (const auto& p : a.object_world) os << p.x() << ' ' << p.y() << ' ' << p.z() << " 60 90 200\n";
  for (const auto& p : a.ibs.vertices) os << p.x() << ' ' << p.y() << ' ' << p.z() << " 255 255 255\n";
  const size_t base = a.body_world.size() + a.object_world.size();
  for (size_t k = 0; k < a.ibs.ridges.size(); ++k) {
    const auto& r = a.ibs.ridges[k];
    const int region = body.label(level, a.site_sample[r.body_site]);
    const Rgb c = region_colour(region);
    os << r.count;
    for (int i = 0; i < r.count; ++i) os << ' ' << base + a.ibs.polygon[r.first + i];
    os << ' ' << int(c[0]) << ' ' << int(c[1]) << ' ' << int(c[2]) << ' ' << a.weights[k] << ' '
       << region << '\n';
  }
}

void write_json(const std::string& path, const pipeline::FrameFeature& f) {
  std::ofstream os(path);
  if (!os) throw BisectorError(Error{"cannot write", path, {}, {}});
  os << std::setprecision(9) << "{\n  \"valid\": " << (f.valid ? "true" : "false")
     << ",\n  \"invalid_reason\": \"" << f.invalid_reason << "\",\n  \"time\": " << f.time
     << ",\n  \"frame_no\": " << f.frame_no << ",\n  \"levels\": [\n";
  for (int r = 0; r < pipeline::kLevelCount; ++r) {
    os << "    {\"regions\": " << pipeline::kLevelSizes[r] << ", \"V\": {";
    for (size_t i = 0; i < f.V[r].size(); ++i)
      os << (i ? ", " : "") << '"' << pipeline::BodyModel::label_name(r, static_cast<int>(i))
         << "\": " << f.V[r][i];
    os << "}}" << (r + 1 < pipeline::kLevelCount ? "," : "") << "\n";
  }
  os << "  ],\n  \"pfh\": [";
  for (int b = 0; b < pipeline::kPfhBins; ++b) os << (b ? ", " : "") << f.pfh[b];
  os << "],\n  \"ibs\": {\"body_sites\": " << f.ibs.body_sites
     << ", \"culled_sites\": " << f.ibs.culled_sites << ", \"object_sites\": " << f.ibs.object_sites
     << ", \"shell_sites\": " << f.ibs.shell_sites << ", \"ridges\": " << f.ibs.ridges
     << ", \"area\": " << f.ibs.area << ", \"weight\": " << f.ibs.weight << "}\n}\n";
}

// Fixed camera: looking at the scene centre from the front-right, above (world +Z up).
struct Camera {
  Eigen::Vector3d eye, centre, right, up, fwd;
  double scale;
  int w, h;
  Eigen::Vector3d project(const Eigen::Vector3d& p) const {  // x, y pixels; z depth
    const Eigen::Vector3d d = p - eye;
    const double z = d.dot(fwd);
    return {w / 2.0 + scale * d.dot(right) / z, h / 2.0 - scale * d.dot(up) / z, z};
  }
};

void write_png(const std::string& path, const pipeline::FrameIbs& a, const pipeline::BodyModel& body,
               const pipeline::FeatureEngine& engine, const RigFrame& frame, int level) {
  const int w = 1000, h = 1000;
  Camera cam;
  cam.centre = 0.5 * (a.scene_min + a.scene_max);
  const double radius = std::max(0.5 * (a.scene_max - a.scene_min).norm(), 0.3);
  cam.fwd = Eigen::Vector3d(-0.75, 0.55, -0.35).normalized();
  cam.eye = cam.centre - 3.2 * radius * cam.fwd;
  cam.right = cam.fwd.cross(Eigen::Vector3d::UnitZ()).normalized();
  cam.up = cam.right.cross(cam.fwd);
  cam.scale = 0.42 * w * 3.2;
  cam.w = w;
  cam.h = h;
  struct Poly {
    std::vector<Eigen::Vector3d> pts;
    double depth;
    double r, g, b, alpha;
  };
  std::vector<Poly> polys;
  const Eigen::Vector3d light = Eigen::Vector3d(0.3, -0.4, 0.85).normalized();
  auto add = [&](const std::vector<Eigen::Vector3d>& world, Eigen::Vector3d n, double r, double g,
                 double b, double alpha) {
    Poly p;
    double depth = 0;
    for (const auto& q : world) {
      p.pts.push_back(cam.project(q));
      depth += p.pts.back().z();
    }
    p.depth = depth / world.size();
    if (n.dot(cam.fwd) > 0) n = -n;
    const double shade = 0.45 + 0.55 * std::abs(n.dot(light));
    p.r = r * shade, p.g = g * shade, p.b = b * shade, p.alpha = alpha;
    polys.push_back(std::move(p));
  };
  // Body: the bone cylinders as quads.
  const auto& pts = body.local_points();
  for (int bi = 0; bi < kBoneCount; ++bi) {
    const Pose& pose = frame.bones[bi];
    // Radius and length from the samples of the bone (the engine owns the rig).
    const size_t k0 = body.bone_begin(static_cast<Bone>(bi)), k1 = body.bone_end(static_cast<Bone>(bi));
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
      const Eigen::Vector3d n =
          pose.orientation * Eigen::Vector3d(std::sin(0.5 * (a0 + a1)), 0, std::cos(0.5 * (a0 + a1)));
      add({at(a0, 0), at(a1, 0), at(a1, len), at(a0, len)}, n, 0.78, 0.76, 0.72, 1.0);
    }
  }
  if (const pipeline::ObjectModel* obj = engine.object()) {
    for (const auto& t : obj->mesh().triangles) {
      std::vector<Eigen::Vector3d> tri;
      for (int i = 0; i < 3; ++i) tri.push_back(frame.object.apply(obj->mesh().vertices[t[i]]));
      const Eigen::Vector3d n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalized();
      add(tri, n, 0.35, 0.5, 0.85, 1.0);
    }
  }
  for (size_t k = 0; k < a.ibs.ridges.size(); ++k) {
    const auto& r = a.ibs.ridges[k];
    if (!(a.weights[k] > 0)) continue;  // draw the part of the IBS that weighs
    std::vector<Eigen::Vector3d> poly;
    for (int i = 0; i < r.count; ++i) poly.push_back(a.ibs.vertices[a.ibs.polygon[r.first + i]]);
    const Rgb c = region_colour(body.label(level, a.site_sample[r.body_site]));
    add(poly, r.normal, c[0] / 255.0, c[1] / 255.0, c[2] / 255.0, 0.85);
  }
  std::sort(polys.begin(), polys.end(), [](const Poly& x, const Poly& y) { return x.depth > y.depth; });
  cairo_surface_t* surf = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h);
  cairo_t* cr = cairo_create(surf);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  for (const Poly& p : polys) {
    cairo_move_to(cr, p.pts[0].x(), p.pts[0].y());
    for (size_t i = 1; i < p.pts.size(); ++i) cairo_line_to(cr, p.pts[i].x(), p.pts[i].y());
    cairo_close_path(cr);
    cairo_set_source_rgba(cr, p.r, p.g, p.b, p.alpha);
    cairo_fill_preserve(cr);
    cairo_set_line_width(cr, 0.6);
    cairo_stroke(cr);
  }
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 18);
  std::ostringstream title;
  title << "IBS, frame " << frame.frame_no << ", regions at level " << level + 1 << " ("
        << pipeline::kLevelSizes[level] << "), " << a.ibs.ridges.size() << " ridges";
  cairo_move_to(cr, 20, 30);
  cairo_show_text(cr, title.str().c_str());
  cairo_destroy(cr);
  const cairo_status_t st = cairo_surface_write_to_png(surf, path.c_str());
  cairo_surface_destroy(surf);
  if (st != CAIRO_STATUS_SUCCESS)
    throw BisectorError(Error{std::string("cannot write PNG: ") + cairo_status_to_string(st), path, {}, {}});
}

}  // namespace

void register_ibs(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "ibs", "Compute the Interaction Bisector Surface of one recorded frame and write it out "
             "as ibs.ply (MeshLab/Blender), ibs.png (a fixed-camera drawing) and feature.json.");
  auto spec = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto level = std::make_shared<int>(3);
  auto config = std::make_shared<std::string>();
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
  cmd->callback([=] {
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
    write_ply(*out + "/ibs.ply", a, engine.body(), lv);
    write_json(*out + "/feature.json", a.feature);
    write_png(*out + "/ibs.png", a, engine.body(), engine, frame, lv);
    std::cout << "frame " << frame_no << " (t = " << frame.time << " s): "
              << (a.feature.valid ? "valid" : "invalid: " + a.feature.invalid_reason) << ", "
              << a.ibs.ridges.size() << " ridges, area " << a.feature.ibs.area << " m^2\n"
              << "wrote " << *out << "/ibs.ply, ibs.png, feature.json\n";
  });
}

}  // namespace bisector::apps
