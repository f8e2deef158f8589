// PYBIND11_MODULE(bisector): errors, version and data directory, and the four parts
// (sessions, features, recognition, live) from their own files.
#include <bisector/data_dir.h>
#include <bisector/version.h>

#include "common.h"

namespace bisector::python {

ConfigPtr config_or_default(const ConfigPtr& c) {
  if (c) return c;
  static ConfigPtr def = std::make_shared<Config>(default_pipeline_config());
  return def;
}

py::dict ibs_summary(const pipeline::IbsSummary& s) {
  py::dict d;
  d["body_sites"] = s.body_sites;
  d["culled_sites"] = s.culled_sites;
  d["object_sites"] = s.object_sites;
  d["shell_sites"] = s.shell_sites;
  d["ridges"] = s.ridges;
  d["area"] = s.area;
  d["weight"] = s.weight;
  return d;
}

}  // namespace bisector::python

PYBIND11_MODULE(bisector, m) {
  namespace py = pybind11;
  using namespace bisector::python;
  m.doc() =
      "bisector: human-object interaction recognition with the Interaction Bisector Surface.\n"
      "Sessions (.bsn), per-frame IBS features, key-frames, DTW retrieval and the live pipeline, "
      "over the same C++ libraries as the `bisector` command line (docs/python.md).";
  m.attr("__version__") = std::string(bisector::kVersion);

  // bisector.Error: what the command line prints after "bisector: error: ". Its attributes
  // say where: `where` (file, device), `offset` (byte), `line`, and the bare `message`.
  static py::exception<bisector::BisectorError> error(m, "Error", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const bisector::BisectorError& e) {
      const bisector::Error& x = e.error();
      // (exception::operator() sets the error; calling the type makes an instance)
      py::object exc = py::handle(error.ptr())(py::str(e.what()));
      exc.attr("message") = x.message;
      exc.attr("where") = x.where;
      exc.attr("offset") = x.offset ? py::object(py::int_(*x.offset)) : py::object(py::none());
      exc.attr("line") = x.line ? py::object(py::int_(*x.line)) : py::object(py::none());
      PyErr_SetObject(error.ptr(), exc.ptr());
    }
  });

  m.def(
      "data_dir",
      [] {
        const bisector::DataDir d = bisector::find_data_dir();
        return py::make_tuple(d.path, d.origin);
      },
      "(path, origin): the bundled data directory (configuration, object meshes) this module "
      "uses and how it was found ('installed', 'BISECTOR_DATA_DIR', 'build tree', ...).");

  py::class_<Config, ConfigPtr>(
      m, "Config", "A pipeline configuration (config/pipeline/default.toml documents it).")
      .def(py::init([](const std::string& path) {
             if (path.empty()) return std::make_shared<Config>(bisector::default_pipeline_config());
             return std::make_shared<Config>(unwrap(bisector::load_pipeline_config(path)), path);
           }),
           py::arg("path") = "",
           "Loads a pipeline configuration TOML; no path: the bundled default.")
      .def_property_readonly("path", [](const Config& c) { return c.path; })
      .def_property_readonly("feature_rate",
                             [](const Config& c) { return c.cfg.live.feature_rate; })
      .def_property_readonly("window_fraction",
                             [](const Config& c) { return c.cfg.dtw.window_fraction; });

  init_session(m);
  init_features(m);
  init_recognition(m);
  init_live(m);
}
