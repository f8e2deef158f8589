// Triangle meshes of the synthetic objects' primitives, and their OBJ files.
#include <bisector/synth/objects.h>

#include <bisector/result.h>

#include <filesystem>
#include <fstream>

#include <fmt/format.h>

namespace bisector::synth {
namespace {

using Eigen::Vector3d;
constexpr int kSegments = 32;      // around cylinders, tori, spheres
constexpr int kTorusRing = 10;     // around a torus tube
constexpr int kSphereRings = 14;

struct Builder {
  TriMesh& mesh;
  const Pose& pose;
  int add(const Vector3d& local) {
    mesh.vertices.push_back(pose.apply(local));
    return static_cast<int>(mesh.vertices.size()) - 1;
  }
  void tri(int a, int b, int c) { mesh.triangles.push_back({a, b, c}); }
  void quad(int a, int b, int c, int d) {  // counter-clockwise a b c d seen from outside
    tri(a, b, c);
    tri(a, c, d);
  }
};

void add_box(Builder& b, const Vector3d& h) {
  int v[8];
  for (int i = 0; i < 8; ++i)
    v[i] = b.add({(i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z()});
  b.quad(v[0], v[2], v[3], v[1]);  // -z
  b.quad(v[4], v[5], v[7], v[6]);  // +z
  b.quad(v[0], v[1], v[5], v[4]);  // -y
  b.quad(v[2], v[6], v[7], v[3]);  // +y
  b.quad(v[0], v[4], v[6], v[2]);  // -x
  b.quad(v[1], v[3], v[7], v[5]);  // +x
}

// A ring of vertices of radius r at height z.
std::vector<int> ring(Builder& b, double r, double z) {
  std::vector<int> out;
  for (int i = 0; i < kSegments; ++i) {
    const double a = 2 * M_PI * i / kSegments;
    out.push_back(b.add({r * std::cos(a), r * std::sin(a), z}));
  }
  return out;
}
// The side wall between two rings (outward if `outward`).
void wall(Builder& b, const std::vector<int>& lo, const std::vector<int>& hi, bool outward) {
  for (int i = 0; i < kSegments; ++i) {
    const int j = (i + 1) % kSegments;
    if (outward)
      b.quad(lo[i], lo[j], hi[j], hi[i]);
    else
      b.quad(lo[i], hi[i], hi[j], lo[j]);
  }
}
// A disc closing a ring (facing +z if `up`).
void cap(Builder& b, const std::vector<int>& r, double z, bool up) {
  const int c = b.add({0, 0, z});
  for (int i = 0; i < kSegments; ++i) {
    const int j = (i + 1) % kSegments;
    if (up)
      b.tri(c, r[i], r[j]);
    else
      b.tri(c, r[j], r[i]);
  }
}
// A flat annulus between an outer and inner ring (facing +z if `up`).
void flat_ring(Builder& b, const std::vector<int>& outer, const std::vector<int>& inner, bool up) {
  for (int i = 0; i < kSegments; ++i) {
    const int j = (i + 1) % kSegments;
    if (up)
      b.quad(inner[i], outer[i], outer[j], inner[j]);
    else
      b.quad(inner[i], inner[j], outer[j], outer[i]);
  }
}

void add_primitive(TriMesh& mesh, const Primitive& p) {
  Builder b{mesh, p.pose};
  const Vector3d& s = p.size;
  switch (p.kind) {
    case Primitive::Kind::box:
      add_box(b, s);
      break;
    case Primitive::Kind::cylinder: {
      auto lo = ring(b, s.x(), -s.z()), hi = ring(b, s.x(), s.z());
      wall(b, lo, hi, true);
      cap(b, lo, -s.z(), false);
      cap(b, hi, s.z(), true);
      break;
    }
    case Primitive::Kind::annulus: {
      auto olo = ring(b, s.x(), -s.z()), ohi = ring(b, s.x(), s.z());
      auto ilo = ring(b, s.y(), -s.z()), ihi = ring(b, s.y(), s.z());
      wall(b, olo, ohi, true);
      wall(b, ilo, ihi, false);
      flat_ring(b, ohi, ihi, true);
      flat_ring(b, olo, ilo, false);
      break;
    }
    case Primitive::Kind::torus: {
      std::vector<int> v;
      for (int i = 0; i < kSegments; ++i)
        for (int k = 0; k < kTorusRing; ++k) {
          const double a = 2 * M_PI * i / kSegments, c = 2 * M_PI * k / kTorusRing;
          const double rr = s.x() + s.y() * std::cos(c);
          v.push_back(b.add({rr * std::cos(a), rr * std::sin(a), s.y() * std::sin(c)}));
        }
      auto id = [&](int i, int k) { return v[(i % kSegments) * kTorusRing + (k % kTorusRing)]; };
      for (int i = 0; i < kSegments; ++i)
        for (int k = 0; k < kTorusRing; ++k) b.quad(id(i, k), id(i + 1, k), id(i + 1, k + 1), id(i, k + 1));
      break;
    }
    case Primitive::Kind::sphere: {
      const int south = b.add({0, 0, -s.x()});
      std::vector<std::vector<int>> rings;
      for (int k = 1; k < kSphereRings; ++k) {
        const double phi = -M_PI / 2 + M_PI * k / kSphereRings;
        rings.push_back(ring(b, s.x() * std::cos(phi), s.x() * std::sin(phi)));
      }
      const int north = b.add({0, 0, s.x()});
      for (int i = 0; i < kSegments; ++i) {
        const int j = (i + 1) % kSegments;
        b.tri(south, rings.front()[j], rings.front()[i]);
        b.tri(north, rings.back()[i], rings.back()[j]);
      }
      for (size_t k = 0; k + 1 < rings.size(); ++k) wall(b, rings[k], rings[k + 1], true);
      break;
    }
  }
}

}  // namespace

TriMesh object_mesh(const ObjectModel& m) {
  TriMesh mesh;
  for (const auto& p : m.parts) add_primitive(mesh, p);
  return mesh;
}

std::string object_obj_text(const ObjectModel& m) {
  const TriMesh mesh = object_mesh(m);
  // The third line keeps the generator's old namespace (bisector::replay::synth): it stands in
  // the committed meshes of config/objects/, which must stay what the generator writes.
  std::string out = fmt::format(
      "# {} - synthetic dataset object (bisector synth), metres.\n"
      "# Object frame: origin at the footprint centre on its support, +Z up at rest.\n"
      "# Generated by bisector::replay::synth::object_obj_text; do not edit by hand.\n"
      "o {}\n",
      m.name, m.name);
  for (const auto& v : mesh.vertices) {
    // Print -0.00000 as 0.00000 so the text does not depend on rounding noise signs.
    auto c = [](double x) { return std::abs(x) < 5e-6 ? 0.0 : x; };
    out += fmt::format("v {:.5f} {:.5f} {:.5f}\n", c(v.x()), c(v.y()), c(v.z()));
  }
  for (const auto& t : mesh.triangles) out += fmt::format("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
  return out;
}

std::vector<std::string> write_object_meshes(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  std::vector<std::string> paths;
  for (const auto& name : object_names()) {
    const std::string path = (std::filesystem::path(dir) / (name + ".obj")).string();
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    const std::string text = object_obj_text(object_model(name));
    f.write(text.data(), static_cast<std::streamsize>(text.size()));
    if (!f) throw BisectorError(Error{"cannot write object mesh", path, {}, {}});
    paths.push_back(path);
  }
  return paths;
}

}  // namespace bisector::synth
