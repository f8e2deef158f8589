// Continuous sessions: one subject and one object, several interactions chained with idle
// standing and walking between them; the object stays where the last interaction left it.
#include "synth_motion.h"
#include "synth_sensors.h"

#include <bisector/replay/synth.h>
#include <bisector/result.h>

#include <filesystem>
#include <fstream>

#include <fmt/format.h>

namespace bisector::replay::synth {

using Eigen::Vector3d;

namespace {

double yaw_of(const Pose& p) {
  const Eigen::Matrix3d r = p.orientation.toRotationMatrix();
  return std::atan2(r(1, 0), r(0, 0));
}

}  // namespace

SynthClip simulate_continuous(const ContinuousOptions& opts, int k) {
  Rng rng(mix_seed(opts.seed, 900 + k));
  const auto& names = object_names();
  const std::string object = !opts.object.empty() ? opts.object : names[(k * 5 + 3) % names.size()];
  const ObjectModel& obj = object_model(object);
  ClipSpec spec;
  spec.id = fmt::format("continuous_{}", k);
  spec.object = object;
  spec.subject.name = fmt::format("C{:02d}", k + 1);
  spec.subject.height = rng.uniform(1.5, 1.95);
  spec.subject.build = rng.uniform(0.9, 1.1);
  spec.subject.left_handed = rng.chance(0.25);
  spec.speed = rng.uniform(0.8, 1.25);
  spec.rate = opts.rate;
  spec.seed = mix_seed(opts.seed, 950 + k);
  const RigConfig rig = subject_rig(spec.subject, object_spec(obj));
  ScriptBuilder b(rig, Vector3d(0, 0, 0), spec.speed);
  MotionCtx c{b, obj, spec, rng};
  c.dom = spec.subject.left_handed ? kLeft : kRight;
  c.obj_world = Pose{Vector3d(1.6, 0.0, 0.0), Eigen::Quaterniond::Identity()};
  ObjectPhase rest;
  rest.mode = ObjectPhase::Mode::rest;
  rest.rest = c.obj_world;
  b.add_phase(rest);
  b.hold(rng.uniform(0.6, 1.2));

  // What can follow what, with this object: only the classes the dataset has clips of for it
  // (Table 1's assignment), so that a database of the dataset can recognise every segment.
  auto in_table = [&](InteractionClass cls) {
    for (const auto& cell : dataset_table())
      if (cell.object == object && cell.cls == cls && cell.count > 0) return true;
    return false;
  };
  std::vector<std::string> at_rest;
  if (in_table(InteractionClass::pick_up)) at_rest.push_back("pick_floor");
  if (in_table(InteractionClass::step_over))
    for (const auto& v : variants_for(object, InteractionClass::step_over)) at_rest.push_back(v);
  for (const auto& v : variants_for(object, InteractionClass::other)) {
    const auto& mv = motion_variant(v);
    if (!mv.starts_held && v != "read" && v != "drink" && v != "put_on") at_rest.push_back(v);
  }
  if (at_rest.empty()) {  // an object the table only has "other" clips of (the hat): any motion
    at_rest.push_back("pick_floor");
    for (const auto& v : variants_for(object, InteractionClass::step_over)) at_rest.push_back(v);
  }
  if (object == "table" || object == "chair")  // heavy: mostly not carried about
    at_rest.push_back(at_rest.back());
  for (int i = 0; i < opts.interactions; ++i) {
    c.spec.amplitude = rng.uniform(0.85, 1.15);
    c.spec.two_hands = rng.chance(0.6);
    c.spec.squat = rng.chance(0.4);
    c.spec.object_offset = 0.0;
    c.spec.object_spin_deg = rng.uniform(-180, 180);
    c.spec.approach_deg = rng.uniform(-40, 40);
    if (c.held) {
      const bool carry = rng.chance(0.4);
      motion_variant(carry ? "carry_front" : "put_floor").perform(c);
    } else {
      const std::string v = at_rest[rng.pick(static_cast<int>(at_rest.size()))];
      const MotionVariant& mv = motion_variant(v);
      // Walk to the stance this interaction needs, facing the object as it lies.
      const Pose rel = mv.placement(c);
      Pose rel_flat = rel;
      rel_flat.position.z() = 0;
      const Pose stance = c.obj_world * rel_flat.inverse();
      const double yaw = yaw_of(stance);
      const Vector3d target(stance.position.x(), stance.position.y(), yaw);
      // Go round the object rather than through it: first to a point beside the stance.
      const Vector3d h = b.heading();
      const Eigen::Vector2d to_obj = (c.obj_world.position - Vector3d(h.x(), h.y(), 0)).head<2>();
      const Eigen::Vector2d to_st = (target - h).head<2>();
      if (to_st.norm() > to_obj.norm()) {
        const Eigen::Vector2d side(-to_obj.y(), to_obj.x());
        const Eigen::Vector2d via = c.obj_world.position.head<2>() +
                                    side.normalized() * (obj.half_extent.head<2>().norm() + 0.7);
        b.walk(Vector3d(via.x(), via.y(), std::atan2(target.y() - via.y(), target.x() - via.x())));
      }
      b.walk(target);
      b.hold(0.2);
      mv.perform(c);
    }
    b.hold(rng.uniform(0.5, 1.5));
  }
  Script s = b.finish(0.5);
  SynthClip clip;
  clip.spec = spec;
  const int n = static_cast<int>(std::floor(s.duration * spec.rate)) + 1;
  for (int i = 0; i < n; ++i) clip.truth.push_back(solve(s, i / spec.rate));
  for (const FrameTruth& f : clip.truth)
    clip.max_penetration = std::max(clip.max_penetration, body_penetration(rig, obj, f));
  Session& ses = clip.session;
  ses.format_version = kSessionFormatVersion;
  ses.rig = rig;
  ses.metadata.subject = spec.subject.name;
  ses.metadata.object = object;
  ses.metadata.sample_rate = spec.rate;
  ses.metadata.notes = fmt::format("synthetic continuous session {} with {} interactions", k,
                                   opts.interactions);
  ses.metadata.extra["generator"] = "bisector synth --continuous";
  ses.metadata.extra["seed"] = std::to_string(opts.seed);
  ses.samples = sense(clip.truth, rig, spec.realism, spec.seed, spec.rate);
  uint32_t id = 1;
  for (const auto& seg : s.segments) {
    Annotation a;
    a.id = id++;
    a.start = seg.start;
    a.end = seg.end;
    a.label = seg.label;
    a.object = object;
    ses.annotations.push_back(a);
  }
  return clip;
}

std::vector<std::string> generate_continuous(const std::string& dir, const ContinuousOptions& opts) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  std::vector<std::string> paths;
  std::string tsv = "session\tannotation\tlabel\tobject\tstart\tend\n";
  for (int k = 0; k < opts.sessions; ++k) {
    const SynthClip clip = simulate_continuous(opts, k);
    const std::string name = fmt::format("continuous_{}.bsn", k);
    const std::string path = (std::filesystem::path(dir) / name).string();
    write_session(path, clip.session);
    paths.push_back(path);
    for (const auto& a : clip.session.annotations)
      tsv += fmt::format("{}\t{}\t{}\t{}\t{:.4f}\t{:.4f}\n", name, a.id, a.label, a.object, a.start, a.end);
  }
  const std::string tp = (std::filesystem::path(dir) / "continuous.tsv").string();
  std::ofstream f(tp, std::ios::binary | std::ios::trunc);
  f << tsv;
  if (!f) throw BisectorError(Error{"cannot write file", tp, {}, {}});
  return paths;
}

}  // namespace bisector::replay::synth
