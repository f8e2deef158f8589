// `bisector calibrate`: record the subject standing still in a known pose and write the rig
// with every body sensor's offset to its bone (and, optionally, the limb lengths implied);
// with --object-pose, also each object sensor's offset to the object resting at that pose.
#include <bisector/drivers/calibration.h>
#include <bisector/live/sources.h>
#include <bisector/text_file.h>

#include <cmath>
#include <cstdio>
#include <iostream>

#include "commands.h"

namespace bisector::apps {
namespace {

void print_offset(uint16_t sensor, const std::string& on, const Pose& offset, size_t samples,
                  double spread) {
  const auto& p = offset.position;
  const auto& q = offset.orientation;
  std::printf(
      "sensor %2u %-16s offset (%+.3f, %+.3f, %+.3f) m  q (%.3f, %.3f, %.3f, %.3f)  "
      "%zu samples, spread %.1f mm\n",
      sensor, on.c_str(), p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z(), samples, spread * 1000);
}

struct CalibrateArgs {
  std::string source, pose = "n", rig_in, out;
  double seconds = 3.0, settle = 0.5;
  bool fit_lengths = false, object_only = false;
  std::vector<double> object_pose;
};

/// The samples of the still pose: `settle` s skipped, then `seconds` s kept (source events
/// reported as they come).
std::vector<SensorSample> read_still(drivers::Source& s, double settle, double seconds) {
  std::vector<SensorSample> kept;
  std::optional<double> t0;
  bool done = false;
  while (!done) {
    drivers::SampleBatch b;
    const auto st = s.read(b, std::chrono::milliseconds(200));
    for (const auto& e : b.events)
      std::fprintf(stderr, "calibrate: %s: %s\n", std::string(drivers::event_kind_name(e.kind)).c_str(),
                   e.message.c_str());
    for (const auto& x : b.samples) {
      if (!t0) t0 = x.host_time;
      const double t = x.host_time - *t0;
      if (t >= settle + seconds)
        done = true;
      else if (t >= settle)
        kept.push_back(x);
    }
    if (st == drivers::ReadStatus::end) break;
  }
  s.stop();
  return kept;
}

void print_calibration(const drivers::CalibrationResult& res, const CalibrateArgs& o) {
  for (const auto& w : res.warnings) std::fprintf(stderr, "calibrate: warning: %s\n", w.c_str());
  if (!o.object_only)
    std::printf("heading %.1f deg, pelvis at (%.3f, %.3f, %.3f) m\n", res.heading * 57.29578, res.pelvis.x(),
                res.pelvis.y(), res.pelvis.z());
  for (const auto& sc : res.sensors)
    print_offset(sc.sensor, std::string(bone_name(sc.bone)), sc.sensor_in_bone, sc.samples, sc.spread);
  for (const auto& oc : res.object_sensors)
    print_offset(oc.sensor, "object " + res.rig.object->name, oc.sensor_in_object, oc.samples, oc.spread);
  if (o.fit_lengths)
    for (int i = 0; i < kBoneCount; ++i)
      std::printf("length %-16s %.3f m\n", std::string(kBoneNames[i]).c_str(), res.rig.bones[i].length);
}

void run_calibrate(const CalibrateArgs& o) {
  auto src = live::open_source(o.source);
  if (!src.ok()) throw BisectorError(src.error());
  drivers::Source& s = **src;
  const RigConfig rig = live::rig_for(o.rig_in, s);
  std::fprintf(stderr, "calibrate: reading %s; hold the %s-pose for %.1f s...\n", s.describe().c_str(),
               o.pose == "t" ? "T" : "N", o.settle + o.seconds);
  const std::vector<SensorSample> kept = read_still(s, o.settle, o.seconds);
  drivers::CalibrationOptions co;
  co.pose = o.pose == "t" ? drivers::CalibrationPose::t_pose : drivers::CalibrationPose::n_pose;
  co.fit_lengths = o.fit_lengths;
  co.object_only = o.object_only;
  if (!o.object_pose.empty()) {
    const auto& v = o.object_pose;
    co.object_pose = drivers::object_rest_pose({v[0], v[1], v[2]}, v[3] * M_PI / 180.0);
  }
  auto res = drivers::calibrate_rig(kept, rig, co);
  if (!res.ok()) throw BisectorError(res.error());
  print_calibration(*res, o);
  if (auto st = write_text_file(o.out, rig_to_toml(res->rig)); !st) throw BisectorError(st.error());
  std::fprintf(stderr, "calibrate: wrote %s\n", o.out.c_str());
}

}  // namespace

void register_calibrate(CLI::App& app) {
  auto o = std::make_shared<CalibrateArgs>();
  CLI::App* c = app.add_subcommand(
      "calibrate",
      "Compute each sensor's offset to its bone: the subject stands still in a known pose "
      "(N-pose: upright, arms hanging, palms in; T-pose: arms straight out sideways, palms "
      "down), feet flat on the floor, while the sensors are read; writes the rig file.");
  c->add_option("--source", o->source,
                "Where the sensors are read from (" +
                    std::string("polhemus-usb, polhemus-serial:PORT, can:IFACE, "
                                "a recorded session, ...; see `bisector live --help`)"))
      ->required();
  c->add_option("--pose", o->pose, "The pose the subject holds: n (N-pose) or t (T-pose)")
      ->check(CLI::IsMember({"n", "t"}))
      ->capture_default_str();
  c->add_option("--seconds", o->seconds, "How long to record the still pose, s")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c->add_option("--settle", o->settle, "Seconds skipped at the start while the subject settles")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  c->add_option("--rig", o->rig_in,
                "Rig with the subject's bone lengths and which sensor is on which bone "
                "(default: the source's rig, else config/rig/default.toml)");
  c->add_flag("--fit-lengths", o->fit_lengths,
              "Also estimate torso, arm and leg lengths from the sensors (needs sensors placed "
              "close to the input rig's offsets)");
  CLI::Option* object_pose =
      c->add_option("--object-pose", o->object_pose,
                    "x,y,z,yaw_deg: the object rests upright at this pose during the recording "
                    "(base centre at x, y, z in metres, world frame; turned yaw_deg about +Z from "
                    "its rest orientation; see docs/rig-setup.md): also calibrate its sensors")
          ->delimiter(',')
          ->expected(4);
  c->add_flag("--object-only", o->object_only,
              "Calibrate only the object sensors (no subject in the pose)")
      ->needs(object_pose);
  c->add_option("-o,--output", o->out, "Rig file (TOML) to write")->required();
  c->callback([o] { run_calibrate(*o); });
}

}  // namespace bisector::apps
