// The IBS PLY and the feature JSON (nlohmann-json).
#include <bisector/viz/ibs_export.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <iomanip>

namespace bisector::viz {

Rgb8 region_colour(int label) {
  const double h = std::fmod(0.11 + 0.618034 * label, 1.0) * 6.0;
  const double s = label % 2 ? 0.65 : 0.9, v = label % 3 == 2 ? 0.75 : 0.95;
  const int i = static_cast<int>(h);
  const double f = h - i, p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  // HSV to RGB: which of v, t, p, q each channel takes in each sixth of the hue circle.
  const double take[4] = {v, t, p, q};
  static constexpr int kSixth[6][3] = {{0, 1, 2}, {3, 0, 2}, {2, 0, 1},
                                       {2, 3, 0}, {1, 2, 0}, {0, 2, 3}};
  const int* c = kSixth[i % 6];
  auto byte = [](double x) { return static_cast<uint8_t>(255 * x); };
  return {byte(take[c[0]]), byte(take[c[1]]), byte(take[c[2]])};
}

Status write_ibs_ply(const std::string& path, const pipeline::FrameIbs& a,
                     const pipeline::BodyModel& body, int level) {
  std::ofstream os(path);
  if (!os) return Error{"cannot write", path, {}, {}};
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
  for (const auto& p : a.body_world)
    os << p.x() << ' ' << p.y() << ' ' << p.z() << " 170 170 170\n";
  for (const auto& p : a.object_world)
    os << p.x() << ' ' << p.y() << ' ' << p.z() << " 60 90 200\n";
  for (const auto& p : a.ibs.vertices)
    os << p.x() << ' ' << p.y() << ' ' << p.z() << " 255 255 255\n";
  const size_t base = a.body_world.size() + a.object_world.size();
  for (size_t k = 0; k < a.ibs.ridges.size(); ++k) {
    const auto& r = a.ibs.ridges[k];
    const int region = body.label(level, a.site_sample[r.body_site]);
    const Rgb8 c = region_colour(region);
    os << r.count;
    for (int i = 0; i < r.count; ++i) os << ' ' << base + a.ibs.polygon[r.first + i];
    os << ' ' << int(c[0]) << ' ' << int(c[1]) << ' ' << int(c[2]) << ' ' << a.weights[k] << ' '
       << region << '\n';
  }
  os.flush();
  if (!os) return Error{"cannot write", path, {}, {}};
  return {};
}

std::string feature_json(const pipeline::FrameFeature& f) {
  // ordered_json: the keys in the order a reader expects them, not sorted.
  using nlohmann::ordered_json;
  ordered_json levels = ordered_json::array();
  for (int r = 0; r < pipeline::kLevelCount; ++r) {
    ordered_json v = ordered_json::object();
    for (size_t i = 0; i < f.V[r].size(); ++i)
      v[pipeline::BodyModel::label_name(r, static_cast<int>(i))] = f.V[r][i];
    levels.push_back(ordered_json{{"regions", pipeline::kLevelSizes[r]}, {"V", std::move(v)}});
  }
  const ordered_json j{{"valid", f.valid},
                       {"invalid_reason", f.invalid_reason},
                       {"time", f.time},
                       {"frame_no", f.frame_no},
                       {"levels", std::move(levels)},
                       {"pfh", f.pfh},
                       {"ibs",
                        {{"body_sites", f.ibs.body_sites},
                         {"culled_sites", f.ibs.culled_sites},
                         {"object_sites", f.ibs.object_sites},
                         {"shell_sites", f.ibs.shell_sites},
                         {"ridges", f.ibs.ridges},
                         {"area", f.ibs.area},
                         {"weight", f.ibs.weight}}}};
  return j.dump(2) + "\n";
}

Status write_feature_json(const std::string& path, const pipeline::FrameFeature& f) {
  std::ofstream os(path);
  if (!os) return Error{"cannot write", path, {}, {}};
  os << feature_json(f);
  os.flush();
  if (!os) return Error{"cannot write", path, {}, {}};
  return {};
}

}  // namespace bisector::viz
