// Features: the body model and object sampling for a rig, the IBS of a frame as arrays, the
// multi-resolution feature V^r, the PFH and the frame distance (pipeline/feature.h).
#include <bisector/pipeline/body_model.h>
#include <bisector/pipeline/object_model.h>

#include "common.h"

namespace bisector::python {
namespace {

using EnginePtr = std::shared_ptr<pipeline::FeatureEngine>;

// The engine of `cfg` (or the default config) for the frame's rig, from the config's cache.
const pipeline::FeatureEngine& engine_for(const Frame& f, const ConfigPtr& cfg) {
  return config_or_default(cfg)->engines->get(*f.rig);
}

std::vector<Feature> compute_all(const pipeline::FeatureEngine& engine,
                                 const std::vector<Frame>& frames, int threads) {
  std::vector<Feature> out(frames.size());
  py::gil_scoped_release nogil;
  recognizer::parallel_for(frames.size(), threads, [&](size_t i) {
    out[i] = {engine.compute(frames[i].frame), frames[i]};
  });
  return out;
}

py::dict ibs_arrays(const pipeline::FeatureEngine& engine, const Frame& frame) {
  pipeline::FrameIbs a;
  {
    py::gil_scoped_release nogil;
    a = engine.analyse(frame.frame);
  }
  const auto& ibs = a.ibs;
  const auto R = static_cast<py::ssize_t>(ibs.ridges.size());
  std::vector<double> vertices(ibs.vertices.size() * 3);
  for (size_t i = 0; i < ibs.vertices.size(); ++i)
    for (int c = 0; c < 3; ++c) vertices[i * 3 + c] = ibs.vertices[i][c];
  std::vector<int32_t> faces, face_ridge, polygon(ibs.polygon.begin(), ibs.polygon.end()),
      polygon_start(R + 1, 0), regions(R * pipeline::kLevelCount);
  std::vector<double> weights(a.weights), areas(R), distances(R), centres(R * 3), normals(R * 3);
  const pipeline::BodyModel& body = engine.body();
  for (py::ssize_t k = 0; k < R; ++k) {
    const auto& r = ibs.ridges[k];
    polygon_start[k] = r.first;
    polygon_start[k + 1] = r.first + r.count;
    for (int i = 1; i + 1 < r.count; ++i) {  // fan: convex polygons
      faces.insert(faces.end(),
                   {ibs.polygon[r.first], ibs.polygon[r.first + i], ibs.polygon[r.first + i + 1]});
      face_ridge.push_back(static_cast<int32_t>(k));
    }
    for (int l = 0; l < pipeline::kLevelCount; ++l)
      regions[k * pipeline::kLevelCount + l] = body.label(l, a.site_sample[r.body_site]);
    areas[k] = r.area;
    distances[k] = r.distance;
    for (int c = 0; c < 3; ++c) centres[k * 3 + c] = r.centre[c], normals[k * 3 + c] = r.normal[c];
  }
  auto points = [](const std::vector<Eigen::Vector3d>& p) {
    std::vector<double> v(p.size() * 3);
    for (size_t i = 0; i < p.size(); ++i)
      for (int c = 0; c < 3; ++c) v[i * 3 + c] = p[i][c];
    return owned_array(std::move(v), {static_cast<py::ssize_t>(p.size()), 3});
  };
  py::dict d;
  const auto T = static_cast<py::ssize_t>(face_ridge.size());
  d["vertices"] =
      owned_array(std::move(vertices), {static_cast<py::ssize_t>(ibs.vertices.size()), 3});
  d["faces"] = owned_array(std::move(faces), {T, 3});
  d["face_ridge"] = owned_array(std::move(face_ridge), {T});
  d["polygon"] = owned_array(std::move(polygon), {static_cast<py::ssize_t>(ibs.polygon.size())});
  d["polygon_start"] = owned_array(std::move(polygon_start), {R + 1});
  d["weights"] = owned_array(std::move(weights), {R});
  d["regions"] = owned_array(std::move(regions), {R, pipeline::kLevelCount});
  d["areas"] = owned_array(std::move(areas), {R});
  d["distances"] = owned_array(std::move(distances), {R});
  d["centres"] = owned_array(std::move(centres), {R, 3});
  d["normals"] = owned_array(std::move(normals), {R, 3});
  d["body_points"] = points(a.body_world);
  d["object_points"] = points(a.object_world);
  d["D"] = a.D;
  d["feature"] = Feature{a.feature, frame};
  return d;
}

py::dict body_samples(const pipeline::FeatureEngine& e) {
  const auto& b = e.body();
  const auto n = static_cast<py::ssize_t>(b.size());
  std::vector<double> pts(n * 3);
  std::vector<int32_t> labels(n * pipeline::kLevelCount);
  for (py::ssize_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) pts[i * 3 + c] = b.local_points()[i][c];
    for (int l = 0; l < pipeline::kLevelCount; ++l)
      labels[i * pipeline::kLevelCount + l] = b.label(l, i);
  }
  py::dict d;
  d["points"] = owned_array(std::move(pts), {n, 3});
  d["labels"] = owned_array(std::move(labels), {n, pipeline::kLevelCount});
  return d;
}

py::object object_samples(const pipeline::FeatureEngine& e) {
  const pipeline::ObjectModel* o = e.object();
  if (!o) return py::none();
  const auto& s = o->samples();
  const auto& mesh = o->mesh();
  std::vector<double> pts(s.size() * 3), verts(mesh.vertices.size() * 3);
  std::vector<int32_t> tris(mesh.triangles.size() * 3);
  for (size_t i = 0; i < s.size(); ++i)
    for (int c = 0; c < 3; ++c) pts[i * 3 + c] = s[i][c];
  for (size_t i = 0; i < mesh.vertices.size(); ++i)
    for (int c = 0; c < 3; ++c) verts[i * 3 + c] = mesh.vertices[i][c];
  for (size_t i = 0; i < mesh.triangles.size(); ++i)
    for (int c = 0; c < 3; ++c) tris[i * 3 + c] = mesh.triangles[i][c];
  py::dict d;
  d["points"] = owned_array(std::move(pts), {static_cast<py::ssize_t>(s.size()), 3});
  d["mesh_vertices"] =
      owned_array(std::move(verts), {static_cast<py::ssize_t>(mesh.vertices.size()), 3});
  d["mesh_triangles"] =
      owned_array(std::move(tris), {static_cast<py::ssize_t>(mesh.triangles.size()), 3});
  return d;
}

}  // namespace

void init_features(py::module_& m) {
  m.attr("level_sizes") =
      py::cast(std::vector<int>(pipeline::kLevelSizes.begin(), pipeline::kLevelSizes.end()));
  m.def(
      "region_names",
      [](int level) {
        if (level < 1 || level > pipeline::kLevelCount)
          throw BisectorError("level must be 1.." + std::to_string(pipeline::kLevelCount) +
                              ", got " + std::to_string(level));
        std::vector<std::string> v;
        for (int i = 0; i < pipeline::kLevelSizes[level - 1]; ++i)
          v.push_back(pipeline::BodyModel::label_name(level - 1, i));
        return v;
      },
      py::arg("level"),
      "Names of the regions of body level 1..5 (2, 6, 14, 28, 38 regions): the keys of `bisector "
      "ibs`'s JSON");

  py::class_<Feature>(m, "Feature", "One frame's feature: V^r per level, the PFH, the IBS summary.")
      .def_property_readonly("valid", [](const Feature& f) { return f.f.valid; })
      .def_property_readonly("invalid_reason", [](const Feature& f) { return f.f.invalid_reason; })
      .def_property_readonly("time", [](const Feature& f) { return f.f.time; })
      .def_property_readonly("frame_no", [](const Feature& f) { return f.f.frame_no; })
      .def_property_readonly("frame", [](const Feature& f) { return f.frame; })
      .def_property_readonly(
          "V",
          [](py::object self) {
            const Feature& f = self.cast<const Feature&>();
            py::list l;
            for (int r = 0; r < pipeline::kLevelCount; ++r)
              l.append(
                  view_array(f.f.V[r].data(), {static_cast<py::ssize_t>(f.f.V[r].size())}, self));
            return l;
          },
          "The multi-resolution feature: 5 read-only float32 arrays (2, 6, 14, 28, 38 region "
          "weights; empty when invalid), views into this Feature")
      .def_property_readonly(
          "pfh",
          [](py::object self) {
            const Feature& f = self.cast<const Feature&>();
            return view_array(f.f.pfh.data(), {pipeline::kPfhBins}, self);
          },
          "The PFH of the IBS: read-only float32 (125,) view, sums to 1 when valid")
      .def_property_readonly("ibs", [](const Feature& f) { return ibs_summary(f.f.ibs); })
      .def(
          "multi",
          [](const Feature& f, int level) {
            if (level < 1 || level > pipeline::kLevelCount)
              throw BisectorError("level must be 1..5, got " + std::to_string(level));
            return std::vector<float>(f.f.V[level - 1]);
          },
          py::arg("level"), "V at level 1..5 as a list")
      .def("__repr__", [](const Feature& f) {
        return std::string("<bisector.Feature frame ") + std::to_string(f.f.frame_no) +
               (f.f.valid ? " valid>" : " invalid: " + f.f.invalid_reason + ">");
      });

  py::class_<pipeline::FeatureEngine, EnginePtr>(
      m, "FeatureEngine",
      "Body and object sampling for one rig, and the features of its frames. Construction "
      "samples the body and the object mesh (bisector.Error if the mesh cannot be loaded).")
      .def(py::init([](RigPtr rig, const ConfigPtr& cfg) {
             if (!rig) throw BisectorError("FeatureEngine needs a rig");
             return std::make_shared<pipeline::FeatureEngine>(*rig, config_or_default(cfg)->cfg);
           }),
           py::arg("rig"), py::arg("config") = nullptr)
      .def(
          "feature",
          [](const pipeline::FeatureEngine& e, const Frame& f) {
            pipeline::FrameFeature x;
            {
              py::gil_scoped_release nogil;
              x = e.compute(f.frame);
            }
            return Feature{std::move(x), f};
          },
          py::arg("frame"))
      .def("features", &compute_all, py::arg("frames"), py::arg("threads") = 0,
           "Features of many frames on `threads` threads (0 = all cores), the GIL released")
      .def("ibs", &ibs_arrays, py::arg("frame"))
      .def("body_samples", &body_samples,
           "The body model's samples: points (N, 3) in their bone's coordinates, labels (N, 5) per "
           "level")
      .def("object_samples", &object_samples,
           "The object's samples and mesh (object coordinates), or None without an object");

  m.def(
      "feature",
      [](const Frame& f, const ConfigPtr& cfg) {
        const auto& e = engine_for(f, cfg);
        pipeline::FrameFeature x;
        {
          py::gil_scoped_release nogil;
          x = e.compute(f.frame);
        }
        return Feature{std::move(x), f};
      },
      py::arg("frame"), py::arg("config") = nullptr,
      "The frame's feature (engines are cached per rig and config)");
  m.def(
      "features",
      [](const std::vector<Frame>& frames, const ConfigPtr& cfg, int threads) {
        if (frames.empty()) return std::vector<Feature>{};
        return compute_all(engine_for(frames[0], cfg), frames, threads);
      },
      py::arg("frames"), py::arg("config") = nullptr, py::arg("threads") = 0,
      "Features of frames of one rig, in parallel with the GIL released");
  m.def(
      "ibs", [](const Frame& f, const ConfigPtr& cfg) { return ibs_arrays(engine_for(f, cfg), f); },
      py::arg("frame"), py::arg("config") = nullptr,
      "The IBS of a frame as new arrays: vertices (V, 3); faces (T, 3) triangles (fans of the\n"
      "ridge polygons) with face_ridge (T,); polygon / polygon_start (the exact polygons);\n"
      "per ridge: weights (R,), regions (R, 5) body region at levels 1..5, areas, distances,\n"
      "centres (R, 3), normals (R, 3); body_points, object_points; D; feature (a Feature).");
  m.def(
      "pfh",
      [](const Frame& f, const ConfigPtr& cfg) {
        const auto x = engine_for(f, cfg).compute(f.frame);
        return std::vector<float>(x.pfh.begin(), x.pfh.end());
      },
      py::arg("frame"), py::arg("config") = nullptr, "The frame's PFH (125 floats)");
  m.def(
      "frame_distance",
      [](const Feature& a, const Feature& b, const ConfigPtr& cfg) {
        return pipeline::frame_distance(a.f, b.f, config_or_default(cfg)->cfg.feature);
      },
      py::arg("a"), py::arg("b"), py::arg("config") = nullptr,
      "d = w1 d_multi + w2 d_PFH (paper eq. 5)");
  m.def(
      "d_multi",
      [](const Feature& a, const Feature& b, const ConfigPtr& cfg) {
        return pipeline::d_multi(a.f, b.f, config_or_default(cfg)->cfg.feature);
      },
      py::arg("a"), py::arg("b"), py::arg("config") = nullptr, "Paper eq. 4");
  m.def(
      "d_pfh", [](const Feature& a, const Feature& b) { return pipeline::d_pfh(a.f, b.f); },
      py::arg("a"), py::arg("b"));
}

}  // namespace bisector::python
