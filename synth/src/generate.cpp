// One synthetic clip: plan the motion (retrying with more clearance if the body would pass
// through the object), solve every frame, add sensor realism, package as a Session.
#include "motion.h"
#include "sensors.h"

#include <bisector/result.h>
#include <bisector/synth/generator.h>

#include <fmt/format.h>

namespace bisector::synth {

using Eigen::Vector3d;

std::string_view class_label(InteractionClass c) {
  switch (c) {
    case InteractionClass::pick_up: return "pick_up";
    case InteractionClass::put_down: return "put_down";
    case InteractionClass::hold: return "hold";
    case InteractionClass::step_over: return "step_over";
    case InteractionClass::other: return "other";
  }
  return "other";
}

InteractionClass class_from_label(std::string_view label) {
  for (int i = 0; i < kClassCount; ++i)
    if (class_label(static_cast<InteractionClass>(i)) == label) return static_cast<InteractionClass>(i);
  throw BisectorError("unknown interaction class '" + std::string(label) + "'");
}

namespace {

double deg(double d) { return d * M_PI / 180; }

Script build_script(const ClipSpec& spec, const MotionVariant& mv, const RigConfig& rig,
                    const ObjectModel& obj, double slack) {
  Rng rng(mix_seed(spec.seed, 1));
  const double yaw0 = deg(spec.start_yaw_deg);
  ScriptBuilder b(rig, Vector3d(0, 0, yaw0), spec.speed);
  MotionCtx c{b, obj, spec, rng};
  c.dom = spec.subject.left_handed ? kLeft : kRight;
  c.slack = slack;
  const double lead_in = rng.uniform(0.4, 0.7), lead_out = rng.uniform(0.35, 0.6);
  if (mv.starts_held) {
    mv.setup_held(c);
    b.hold(lead_in);
    mv.perform(c);
  } else {
    const double psi = yaw0 + deg(spec.approach_deg);
    const Vector3d stance(spec.approach_dist * std::cos(psi), spec.approach_dist * std::sin(psi), psi);
    const Pose rel = mv.placement(c);
    c.obj_world = heading_pose(stance) * rel;
    ObjectPhase rest;
    rest.mode = ObjectPhase::Mode::rest;
    rest.rest = c.obj_world;
    b.add_phase(rest);
    b.hold(lead_in);
    b.walk(stance);
    b.hold(0.15);
    mv.perform(c);
  }
  return b.finish(lead_out);
}

std::vector<FrameTruth> solve_all(const Script& s, double rate, int stride = 1) {
  const int n = static_cast<int>(std::floor(s.duration * rate)) + 1;
  std::vector<FrameTruth> out;
  out.reserve(n / stride + 1);
  for (int i = 0; i < n; i += stride) out.push_back(solve(s, i / rate));
  return out;
}

std::string fmt_num(double v) { return fmt::format("{:.4f}", v); }

}  // namespace

SynthClip simulate_clip(const ClipSpec& spec) {
  if (!(spec.rate > 0 && spec.rate <= 10000))
    throw BisectorError(fmt::format("synthetic clip {}: rate {} Hz is out of range", spec.id, spec.rate));
  const ObjectModel& obj = object_model(spec.object);
  const MotionVariant& mv = motion_variant(spec.variant);
  const RigConfig rig = subject_rig(spec.subject, object_spec(obj));
  SynthClip clip;
  clip.spec = spec;
  // Plan, check for interpenetration on a coarse grid of frames, retry with more room.
  std::optional<Script> best;
  double best_pen = 1e9;
  for (int attempt = 0; attempt < 5; ++attempt) {
    Script s = build_script(spec, mv, rig, obj, 0.04 * attempt);
    const double pen = script_penetration(s, obj, 0.0, s.duration);
    if (pen < best_pen) {
      best_pen = pen;
      best = std::move(s);
      clip.attempts = attempt + 1;
    }
    if (pen < kReplanPenetration) break;
  }
  const Script& s = *best;
  clip.truth = solve_all(s, spec.rate);
  clip.max_penetration = best_pen;
  for (const FrameTruth& f : clip.truth) clip.max_grip_miss = std::max(clip.max_grip_miss, f.grip_miss);

  replay::Session& ses = clip.session;
  ses.format_version = replay::kSessionFormatVersion;
  ses.rig = rig;
  ses.metadata.subject = spec.subject.name;
  ses.metadata.object = spec.object;
  ses.metadata.sample_rate = spec.rate;
  ses.metadata.notes = fmt::format("synthetic clip {}: {} {} ({})", spec.id, class_label(spec.cls),
                                   spec.object, spec.variant);
  auto& x = ses.metadata.extra;
  x["generator"] = "bisector synth";
  x["clip"] = spec.id;
  x["class"] = std::string(class_label(spec.cls));
  x["variant"] = spec.variant;
  x["seed"] = std::to_string(spec.seed);
  x["height"] = fmt_num(spec.subject.height);
  x["build"] = fmt_num(spec.subject.build);
  x["handedness"] = spec.subject.left_handed ? "left" : "right";
  x["speed"] = fmt_num(spec.speed);
  x["amplitude"] = fmt_num(spec.amplitude);
  x["approach_deg"] = fmt_num(spec.approach_deg);
  x["approach_dist"] = fmt_num(spec.approach_dist);
  x["two_hands"] = spec.two_hands ? "1" : "0";
  x["squat"] = spec.squat ? "1" : "0";
  x["support"] = spec.on_table || spec.variant == "pick_table" ? "table 0.73 m" : "floor";
  ses.samples = sense(clip.truth, rig, spec.realism, mix_seed(spec.seed, 2), spec.rate);
  uint32_t id = 1;
  for (const ScriptSegment& seg : s.segments) {
    replay::Annotation a;
    a.id = id++;
    a.start = seg.start;
    a.end = seg.end;
    a.label = seg.label;
    a.object = spec.object;
    ses.annotations.push_back(a);
  }
  return clip;
}

replay::Session generate_clip(const ClipSpec& spec) { return simulate_clip(spec).session; }

void write_session(const std::string& path, const replay::Session& s) {
  replay::SessionWriterOptions opts;
  opts.flush_interval = 0.5;
  opts.sync_interval = 0.0;  // generated data: no need to fdatasync as we go
  replay::SessionWriter w(path, s.metadata, s.rig, opts);
  w.write(s.samples);
  for (const auto& a : s.annotations) w.annotate(a);
  w.close();
}

}  // namespace bisector::synth
