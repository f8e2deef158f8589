// Shared pieces of the Python module: the wrapped types, the default configuration and its
// feature engines, errors as exceptions, and numpy arrays that own (or view) C++ memory.
#pragma once

#include <bisector/pipeline/feature.h>
#include <bisector/pipeline_config.h>
#include <bisector/recognizer/indexer.h>
#include <bisector/result.h>
#include <bisector/rig.h>
#include <bisector/sample.h>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace bisector::python {

namespace py = pybind11;

/// A pipeline configuration and the feature engines made for it (one per body and object).
struct Config {
  PipelineConfig cfg;
  std::string path;  ///< the TOML it came from; empty for the bundled default
  std::shared_ptr<recognizer::EngineCache> engines;
  explicit Config(PipelineConfig c, std::string p = {})
      : cfg(std::move(c)),
        path(std::move(p)),
        engines(std::make_shared<recognizer::EngineCache>(cfg)) {}
};
using ConfigPtr = std::shared_ptr<Config>;
/// `c`, or the bundled default configuration (loaded once) when `c` is None.
ConfigPtr config_or_default(const ConfigPtr& c);

using RigPtr = std::shared_ptr<RigConfig>;  // pybind11 holders cannot be of const types

/// One assembled frame with the rig it belongs to (the rig gives the body sizes and object).
struct Frame {
  RigFrame frame;
  RigPtr rig;
};

/// One frame's feature, with its frame (the recognition methods want both).
struct Feature {
  pipeline::FrameFeature f;
  Frame frame;
};

/// The value of `r`, or BisectorError carrying its Error (raised as bisector.Error).
template <typename T>
T unwrap(Result<T> r) {
  if (!r.ok()) throw BisectorError(r.error());
  return std::move(r).value();
}

/// A numpy array owning `v` (moved, not copied) of the given shape.
template <typename T>
py::array_t<T> owned_array(std::vector<T>&& v, std::vector<py::ssize_t> shape) {
  auto* heap = new std::vector<T>(std::move(v));
  py::capsule free_when_done(heap, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(shape, heap->data(), free_when_done);
}

/// A read-only numpy view of `n` values at `data`, kept alive by `owner`.
template <typename T>
py::array_t<T> view_array(const T* data, std::vector<py::ssize_t> shape, py::handle owner) {
  py::array_t<T> a(shape, data, owner);
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

/// Poses as rows of 7: x, y, z, qw, qx, qy, qz.
inline void put_pose(double* out, const Pose& p) {
  out[0] = p.position.x(), out[1] = p.position.y(), out[2] = p.position.z();
  out[3] = p.orientation.w(), out[4] = p.orientation.x(), out[5] = p.orientation.y(),
  out[6] = p.orientation.z();
}

/// The IBS summary of a feature as a dict.
py::dict ibs_summary(const pipeline::IbsSummary& s);

void init_session(py::module_& m);
void init_features(py::module_& m);
void init_recognition(py::module_& m);
void init_live(py::module_& m);

}  // namespace bisector::python
