// bisector.open_session(): a recorded session's metadata, samples (as numpy arrays), frames and
// segments, and writing segments back (replay/session.h, pipeline/frame_assembly.h).
#include <bisector/pipeline/frame_assembly.h>
#include <bisector/replay/session.h>

#include <map>

#include "common.h"

namespace bisector::python {
namespace {

struct Session {
  replay::ReadSession rs;
  RigPtr rig;
};
using SessionPtr = std::shared_ptr<Session>;

py::dict segment_dict(const replay::Annotation& a) {
  py::dict d;
  d["id"] = a.id;
  d["start"] = a.start;
  d["end"] = a.end;
  d["label"] = a.label;
  d["object"] = a.object;
  return d;
}

// Samples on a grid: one row per device frame (a run of one frame_no), one column per rig
// sensor (RigConfig::sensor_ids order). Absent readings: pose and times NaN, status 255.
py::dict sample_grid(const Session& s) {
  const auto ids = s.rig->sensor_ids();
  std::map<uint16_t, size_t> col;
  for (size_t i = 0; i < ids.size(); ++i) col[ids[i]] = i;
  const auto& samples = s.rs.session.samples;
  size_t rows = 0;
  for (size_t i = 0; i < samples.size(); ++i)
    if (i == 0 || samples[i].frame_no != samples[i - 1].frame_no) ++rows;
  const size_t S = ids.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> pose(rows * S * 7, nan), host(rows * S, nan), device(rows * S, nan);
  std::vector<uint8_t> status(rows * S, 255);
  std::vector<float> quality(rows * S, 0.0f);
  std::vector<uint64_t> frame_no(rows, 0);
  size_t unknown = 0;
  long row = -1;
  for (size_t i = 0; i < samples.size(); ++i) {
    const SensorSample& x = samples[i];
    if (i == 0 || x.frame_no != samples[i - 1].frame_no) frame_no[++row] = x.frame_no;
    const auto c = col.find(x.sensor_id);
    if (c == col.end()) {
      ++unknown;
      continue;
    }
    const size_t k = row * S + c->second;
    put_pose(&pose[k * 7], Pose{x.position, x.orientation});
    host[k] = x.host_time;
    device[k] = x.device_time;
    status[k] = static_cast<uint8_t>(x.status);
    quality[k] = x.quality;
  }
  const auto R = static_cast<py::ssize_t>(rows), C = static_cast<py::ssize_t>(S);
  py::dict d;
  d["pose"] = owned_array(std::move(pose), {R, C, 7});
  d["status"] = owned_array(std::move(status), {R, C});
  d["quality"] = owned_array(std::move(quality), {R, C});
  d["host_time"] = owned_array(std::move(host), {R, C});
  d["device_time"] = owned_array(std::move(device), {R, C});
  d["frame_no"] = owned_array(std::move(frame_no), {R});
  d["sensor_ids"] = owned_array(std::vector<uint16_t>(ids), {C});
  d["unknown_sensor_samples"] = unknown;
  return d;
}

// Every sample in file order as a structured array with the columns of `bisector export csv`.
py::array sample_table(const Session& s) {
  struct Row {
    uint16_t sensor_id;
    uint8_t status;
    float quality;
    uint64_t frame_no;
    double device_time, host_time, x, y, z, qw, qx, qy, qz;
  };
  py::list names, formats, offsets;
  auto field = [&](const char* n, const char* f, size_t off) {
    names.append(n), formats.append(f), offsets.append(off);
  };
  field("sensor_id", "<u2", offsetof(Row, sensor_id));
  field("status", "u1", offsetof(Row, status));
  field("quality", "<f4", offsetof(Row, quality));
  field("frame_no", "<u8", offsetof(Row, frame_no));
  const char* doubles[] = {"device_time", "host_time", "x", "y", "z", "qw", "qx", "qy", "qz"};
  for (int i = 0; i < 9; ++i)
    field(doubles[i], "<f8", offsetof(Row, device_time) + i * sizeof(double));
  py::dict spec;
  spec["names"] = names, spec["formats"] = formats, spec["offsets"] = offsets,
  spec["itemsize"] = sizeof(Row);
  const py::dtype dt = py::dtype::from_args(spec);
  const auto& samples = s.rs.session.samples;
  py::array out(dt, py::array::ShapeContainer{static_cast<py::ssize_t>(samples.size())});
  auto* rows = static_cast<Row*>(out.mutable_data());
  for (size_t i = 0; i < samples.size(); ++i) {
    const SensorSample& x = samples[i];
    rows[i] = {x.sensor_id,       static_cast<uint8_t>(x.status),
               x.quality,         x.frame_no,
               x.device_time,     x.host_time,
               x.position.x(),    x.position.y(),
               x.position.z(),    x.orientation.w(),
               x.orientation.x(), x.orientation.y(),
               x.orientation.z()};
  }
  return out;
}

std::vector<Frame> frames_of(const Session& s, const ConfigPtr& cfg) {
  std::vector<RigFrame> rf;
  {
    py::gil_scoped_release nogil;
    rf = pipeline::assemble_frames(s.rs.session.samples, *s.rig, config_or_default(cfg)->cfg.live);
  }
  std::vector<Frame> out;
  out.reserve(rf.size());
  for (auto& f : rf) out.push_back({f, s.rig});
  return out;
}

}  // namespace

void init_session(py::module_& m) {
  py::class_<RigConfig, RigPtr>(
      m, "Rig",
      "The rig: which sensor is on which bone or on the object, the subject's body sizes.")
      .def_property_readonly("name", [](const RigConfig& r) { return r.name; })
      .def_property_readonly("subject", [](const RigConfig& r) { return r.subject; })
      .def_property_readonly("height", [](const RigConfig& r) { return r.height; })
      .def_property_readonly("object",
                             [](const RigConfig& r) -> py::object {
                               return r.object ? py::object(py::str(r.object->name))
                                               : py::object(py::none());
                             })
      .def_property_readonly(
          "mesh", [](const RigConfig& r) { return resolve_mesh(r); },
          "The object mesh file, resolved (empty without an object)")
      .def_property_readonly(
          "sensor_ids", [](const RigConfig& r) { return r.sensor_ids(); },
          "Body sensors in bone order, then the object's: the columns of samples()")
      .def_property_readonly("bones",
                             [](const RigConfig& r) {
                               py::dict d;
                               for (int i = 0; i < kBoneCount; ++i) {
                                 py::dict b;
                                 b["length"] = r.bones[i].length;
                                 b["radius"] = r.bones[i].radius;
                                 b["sensor"] = r.bones[i].sensor
                                                   ? py::object(py::int_(*r.bones[i].sensor))
                                                   : py::object(py::none());
                                 d[py::str(std::string(kBoneNames[i]))] = b;
                               }
                               return d;
                             })
      .def("to_toml", [](const RigConfig& r) { return rig_to_toml(r); });
  m.def(
      "load_rig",
      [](const std::string& path) { return std::make_shared<RigConfig>(unwrap(load_rig(path))); },
      py::arg("path"), "Loads and validates a rig TOML (bisector.Error names the file and key).");
  m.def(
      "default_rig", [] { return std::make_shared<RigConfig>(default_rig()); },
      "The bundled default rig.");
  m.attr("bone_names") = py::cast(std::vector<std::string>(kBoneNames.begin(), kBoneNames.end()));
  m.attr("status_names") =
      py::cast(std::vector<std::string>{"ok", "missing", "out_of_range", "distorted", "invalid"});

  py::class_<Frame>(m, "Frame", "One assembled frame: 14 bone poses and the object pose.")
      .def_property_readonly("time", [](const Frame& f) { return f.frame.time; })
      .def_property_readonly("frame_no", [](const Frame& f) { return f.frame.frame_no; })
      .def_property_readonly("rig", [](const Frame& f) { return f.rig; })
      .def_property_readonly(
          "bones",
          [](const Frame& f) {
            std::vector<double> v(kBoneCount * 7);
            for (int i = 0; i < kBoneCount; ++i) put_pose(&v[i * 7], f.frame.bones[i]);
            return owned_array(std::move(v), {kBoneCount, 7});
          },
          "(14, 7) array of world-from-bone poses: x, y, z, qw, qx, qy, qz (a copy)")
      .def_property_readonly("bone_valid",
                             [](const Frame& f) {
                               return std::vector<bool>(f.frame.bone_valid.begin(),
                                                        f.frame.bone_valid.end());
                             })
      .def_property_readonly("object",
                             [](const Frame& f) {
                               std::vector<double> v(7);
                               put_pose(v.data(), f.frame.object);
                               return owned_array(std::move(v), {7});
                             })
      .def_property_readonly("object_valid", [](const Frame& f) { return f.frame.object_valid; })
      .def_property_readonly(
          "valid", [](const Frame& f) { return f.frame.body_valid() && f.frame.object_valid; })
      .def("__repr__", [](const Frame& f) {
        return "<bisector.Frame " + std::to_string(f.frame.frame_no) +
               " t=" + std::to_string(f.frame.time) + ">";
      });

  py::class_<Session, SessionPtr>(m, "Session",
                                  "A recorded session (.bsn), read whole into memory.")
      .def_property_readonly("path", [](const Session& s) { return s.rs.path; })
      .def_property_readonly("format_version",
                             [](const Session& s) { return s.rs.session.format_version; })
      .def_property_readonly("metadata",
                             [](const Session& s) {
                               const auto& md = s.rs.session.metadata;
                               py::dict d;
                               d["subject"] = md.subject;
                               d["object"] = md.object;
                               d["notes"] = md.notes;
                               d["sample_rate"] = md.sample_rate;
                               d["extra"] = md.extra;
                               return d;
                             })
      .def_property_readonly("rig", [](const Session& s) { return s.rig; })
      .def_property_readonly(
          "damage",
          [](const Session& s) -> py::object {
            if (!s.rs.damage) return py::none();
            py::dict d;
            d["offset"] = s.rs.damage->offset;
            d["reason"] = s.rs.damage->reason;
            return d;
          },
          "None, or {'offset', 'reason'} of the first bad record (what came before it was read)")
      .def_property_readonly(
          "segments",
          [](const Session& s) {
            py::list l;
            for (const auto& a : s.rs.session.annotations) l.append(segment_dict(a));
            return l;
          },
          "The labelled segments: dicts of id, start, end (s, host time), label, object")
      .def_property_readonly("events",
                             [](const Session& s) {
                               py::list l;
                               for (const auto& e : s.rs.session.events) {
                                 py::dict d;
                                 d["kind"] = std::string(drivers::event_kind_name(e.kind));
                                 d["time"] = e.time;
                                 d["count"] = e.count;
                                 d["message"] = e.message;
                                 l.append(d);
                               }
                               return l;
                             })
      .def_property_readonly("sample_count",
                             [](const Session& s) { return s.rs.session.samples.size(); })
      .def_property_readonly("start_time",
                             [](const Session& s) { return replay::session_start(s.rs.session); })
      .def(
          "summary",
          [](const Session& s) {
            const auto x = replay::summarize(s.rs.session);
            py::dict d;
            d["samples"] = x.samples, d["frames"] = x.frames, d["duration"] = x.duration;
            d["nominal_rate"] = x.nominal_rate, d["measured_rate"] = x.measured_rate;
            d["missing_samples"] = x.missing_samples, d["frame_gaps"] = x.frame_gaps;
            d["dropped_frames"] = x.dropped_frames, d["events"] = x.events;
            return d;
          },
          "What `bisector info` reports: counts, timing, data quality")
      .def("samples", &sample_grid,
           "The samples on a grid, as a dict of new arrays (copied once out of the session):\n"
           "pose (N, S, 7) float64 x, y, z, qw, qx, qy, qz per device frame N and rig sensor S\n"
           "(S = 16 for the standard rig; columns in rig.sensor_ids order); status (N, S) uint8\n"
           "(bisector.status_names; 255 = no reading in that frame); quality (N, S); host_time,\n"
           "device_time (N, S) s; frame_no (N,); sensor_ids (S,).")
      .def("sample_table", &sample_table,
           "Every sample in file order as a structured array with the columns of `bisector "
           "export csv` (sensor_id, status, quality, frame_no, device_time, host_time, x, y, z, "
           "qw, qx, qy, qz).")
      .def("frames", &frames_of, py::arg("config") = nullptr,
           "The assembled frames (the rig's calibration applied), as the pipeline sees them")
      .def(
          "frame",
          [](const Session& s, long i, const ConfigPtr& cfg) {
            auto fr = frames_of(s, cfg);
            if (i < 0 || i >= static_cast<long>(fr.size()))
              throw BisectorError(Error{"frame " + std::to_string(i) +
                                            " does not exist (the session has " +
                                            std::to_string(fr.size()) + " frames)",
                                        s.rs.path,
                                        {},
                                        {}});
            return fr[i];
          },
          py::arg("index"), py::arg("config") = nullptr, "Assembled frame `index` (0-based)")
      .def(
          "annotate",
          [](Session& s, double start, double end, const std::string& label,
             const std::string& object) {
            if (!(end > start)) throw BisectorError("the segment's end must be after its start");
            replay::Annotation a{0, start, end, label, object};
            a.id = unwrap(replay::append_annotation(s.rs.path, a));
            s.rs.session.annotations.push_back(a);
            return a.id;
          },
          py::arg("start"), py::arg("end"), py::arg("label"), py::arg("object") = "",
          "Appends a labelled segment to the file (times in s, host time as `segments`); returns "
          "its id")
      .def(
          "remove_segment",
          [](Session& s, uint32_t id) {
            const Status st = replay::remove_annotation(s.rs.path, id);
            if (!st.ok()) throw BisectorError(st.error());
            auto& v = s.rs.session.annotations;
            std::erase_if(v, [id](const replay::Annotation& a) { return a.id == id; });
          },
          py::arg("id"), "Appends a removal of segment `id` to the file")
      .def("__len__", [](const Session& s) { return s.rs.session.samples.size(); })
      .def("__repr__", [](const Session& s) {
        return "<bisector.Session " + s.rs.path + ": " +
               std::to_string(s.rs.session.samples.size()) + " samples>";
      });

  m.def(
      "open_session",
      [](const std::string& path) {
        auto s = std::make_shared<Session>();
        {
          py::gil_scoped_release nogil;
          s->rs = unwrap(replay::read_session(path));
        }
        s->rig = std::make_shared<RigConfig>(s->rs.session.rig);
        return s;
      },
      py::arg("path"),
      "Reads a session file. bisector.Error (as `bisector info` reports it) if it cannot be read; "
      "a damaged tail is salvaged (Session.damage says where).");
}

}  // namespace bisector::python
