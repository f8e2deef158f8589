// Pipeline types to monitor messages.
#include <bisector/monitor/frames.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <numeric>
#include <unordered_map>

namespace bisector::monitor {
namespace {

std::array<float, 3> f3(const Eigen::Vector3d& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

PartPose part(const Pose& p, bool valid, SensorStatus reported) {
  PartPose r;
  r.position = f3(p.position);
  const Eigen::Quaterniond q = p.orientation.normalized();
  r.orientation = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
  // A missing part's pose may be anything (NaN included): the page keeps its last one.
  if (!valid) r = PartPose{};
  r.status = part_status(valid, reported);
  return r;
}

}  // namespace

PartStatus part_status(bool valid, SensorStatus reported) {
  if (valid) {
    if (reported == SensorStatus::ok) return PartStatus::ok;
    return reported == SensorStatus::distorted ? PartStatus::distorted : PartStatus::held;
  }
  if (reported == SensorStatus::out_of_range) return PartStatus::out_of_range;
  return reported == SensorStatus::invalid ? PartStatus::invalid : PartStatus::missing;
}

PosesFrame poses_frame(const RigFrame& f) {
  PosesFrame m;
  m.time = f.time;
  m.frame_no = f.frame_no;
  for (int b = 0; b < kBoneCount; ++b) m.parts[b] = part(f.bones[b], f.bone_valid[b], f.part_status[b]);
  m.parts[kBoneCount] = part(f.object, f.object_valid, f.part_status[kBoneCount]);
  return m;
}

IbsFrame ibs_frame(const pipeline::FrameIbs& a, const pipeline::BodyModel& body, int level, size_t byte_budget) {
  IbsFrame m;
  m.time = a.feature.time;
  m.frame_no = a.feature.frame_no;
  m.level = static_cast<uint8_t>(std::clamp(level, 0, 4));
  const auto& ridges = a.ibs.ridges;
  std::vector<size_t> order(ridges.size());
  std::iota(order.begin(), order.end(), size_t{0});
  auto weight = [&](size_t i) { return i < a.weights.size() ? a.weights[i] : 0.0; };
  std::stable_sort(order.begin(), order.end(), [&](size_t x, size_t y) { return weight(x) > weight(y); });
  double wmax = 0.0;
  for (size_t i : order) wmax = std::max(wmax, weight(i));
  std::unordered_map<int, uint32_t> vmap;  // Voronoi vertex -> index in m.vertices
  for (size_t i : order) {
    const auto& r = ridges[i];
    if (r.count < 3) continue;
    // Worst case for this ridge: all its vertices new.
    if (ibs_frame_bytes(m.vertices.size() + r.count, m.faces.size() + r.count - 2) > byte_budget) break;
    const int site = r.body_site;
    const int sample = site >= 0 && static_cast<size_t>(site) < a.site_sample.size() ? a.site_sample[site] : -1;
    const uint8_t region = sample >= 0 && static_cast<size_t>(sample) < body.size()
                               ? static_cast<uint8_t>(body.label(m.level, static_cast<size_t>(sample)))
                               : 0;
    auto vid = [&](int k) {
      const int v = a.ibs.polygon[r.first + k];
      auto [it, added] = vmap.emplace(v, static_cast<uint32_t>(m.vertices.size()));
      if (added) m.vertices.push_back(f3(a.ibs.vertices[v]));
      return it->second;
    };
    const uint32_t v0 = vid(0);
    uint32_t prev = vid(1);
    for (int k = 2; k < r.count; ++k) {
      const uint32_t cur = vid(k);
      m.faces.push_back({v0, prev, cur});
      m.region.push_back(region);
      m.weight.push_back(wmax > 0 ? static_cast<float>(weight(i) / wmax) : 0.0f);
      prev = cur;
    }
  }
  return m;
}

MeshFrame mesh_frame(const pipeline::TriangleMesh& mesh, size_t max_faces) {
  MeshFrame m;
  m.vertices.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) m.vertices.push_back(f3(v));
  const size_t step = mesh.triangles.size() > max_faces ? (mesh.triangles.size() + max_faces - 1) / max_faces : 1;
  for (size_t i = 0; i < mesh.triangles.size(); i += step) {
    const auto& t = mesh.triangles[i];
    m.faces.push_back({static_cast<uint32_t>(t.x()), static_cast<uint32_t>(t.y()), static_cast<uint32_t>(t.z())});
  }
  return m;
}

nlohmann::json rig_json(const RigConfig& rig) {
  nlohmann::json bones = nlohmann::json::array();
  for (int b = 0; b < kBoneCount; ++b)
    bones.push_back({{"name", std::string(kBoneNames[b])}, {"length", rig.bones[b].length}, {"radius", rig.bones[b].radius}});
  return {{"name", rig.name},
          {"bones", bones},
          {"object", rig.object ? nlohmann::json(rig.object->name) : nlohmann::json(nullptr)}};
}

}  // namespace bisector::monitor
