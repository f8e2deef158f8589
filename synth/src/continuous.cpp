// Continuous sessions: one subject and one object, several interactions chained with idle
// standing and walking between them; the object stays where the last interaction left it.
#include "motion.h"
#include "sensors.h"

#include <bisector/synth/generator.h>

#include <algorithm>
#include <bisector/result.h>

#include <filesystem>
#include <fstream>

#include <fmt/format.h>

namespace bisector::synth {

using Eigen::Vector3d;

namespace {

double yaw_of(const Pose& p) {
  const Eigen::Matrix3d r = p.orientation.toRotationMatrix();
  return std::atan2(r(1, 0), r(0, 0));
}

using Eigen::Vector2d;

// Distance from `c` to the segment a-b.
double segment_distance(const Vector2d& a, const Vector2d& b, const Vector2d& c) {
  const Vector2d ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 1e-12 ? std::clamp((c - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (a + t * ab - c).norm();
}

// Walks to the stance `target` (x, y, yaw) without passing through the object, which keeps a
// disc of radius `keep` around `centre` clear of the body: out of the disc first if inside it
// (turning away from the object), round the disc by a waypoint if the way crosses it, to a
// point `behind` m behind the stance, then straight up to the stance. Each leg faces its
// direction of travel (turning on the spot first where the turn is large).
void walk_around(ScriptBuilder& b, const Vector3d& target, const Vector2d& centre, double keep,
                 double behind) {
  auto leg = [&](const Vector2d& to) {
    const Vector3d h = b.heading();
    const Vector2d d = to - h.head<2>();
    if (d.norm() < 0.03) return;
    const double yaw = std::atan2(d.y(), d.x());
    if (std::abs(wrap_pi(yaw - h.z())) > M_PI / 2) b.walk(Vector3d(h.x(), h.y(), yaw));
    b.walk(Vector3d(to.x(), to.y(), yaw));
  };
  const Vector2d stance = target.head<2>();
  const Vector2d facing(std::cos(target.z()), std::sin(target.z()));
  const Vector2d via = stance - facing * behind;
  Vector2d here = b.heading().head<2>();
  // Straight there if the way never comes closer to the object than the stance itself (the
  // object was pushed ahead, or the stance is on this side).
  if (segment_distance(here, stance, centre) >= (stance - centre).norm() - 0.02) {
    leg(stance);
    b.walk(target);
    return;
  }
  if ((here - centre).norm() < keep) {
    Vector2d out = here - centre;
    if (out.norm() < 1e-6) out = -facing;
    here = centre + out.normalized() * (keep + 0.05);
    leg(here);
  }
  if (segment_distance(here, via, centre) < keep) {
    // Round the side of the disc the straight way passes nearer to.
    const Vector2d d = (via - here).normalized();
    Vector2d n(-d.y(), d.x());
    if (n.dot(centre - here) > 0) n = -n;
    for (double k = 1.1; k < 4.0; k *= 1.2) {
      const Vector2d w = centre + n * keep * k;
      if (segment_distance(here, w, centre) >= keep && segment_distance(w, via, centre) >= keep) {
        leg(w);
        break;
      }
    }
  }
  leg(via);
  leg(stance);
  b.walk(target);
}

// The plan of continuous session k (its spec is set as well).
Script plan_continuous(const ContinuousOptions& opts, int k, ClipSpec& spec) {
  Rng rng(mix_seed(opts.seed, 900 + k));
  const auto& names = object_names();
  const std::string object = !opts.object.empty() ? opts.object : names[(k * 5 + 3) % names.size()];
  const ObjectModel& obj = object_model(object);
  spec = ClipSpec{};
  spec.id = fmt::format("continuous_{}", k);
  spec.object = object;
  spec.subject.name = fmt::format("C{:02d}", k + 1);
  spec.subject.height = rng.uniform(1.5, 1.95);
  spec.subject.build = rng.uniform(0.9, 1.1);
  spec.subject.left_handed = rng.chance(0.25);
  if (opts.variation.shape) {
    Rng shape(mix_seed(opts.seed, 980 + k));  // own stream: the draws above are unchanged
    for (double& v : spec.subject.proportions) v = std::clamp(1.0 + kProportionSigma * shape.normal(), 0.9, 1.1);
    for (double& v : spec.subject.girth) v = std::clamp(1.0 + kGirthSigma * shape.normal(), 0.8, 1.2);
  }
  if (!opts.variation.sensors) spec.realism = without_sensor_variation(spec.realism);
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
  // The room kept around the object while walking: its footprint, the body's half width and
  // a margin.
  const double keep0 = obj.half_extent.head<2>().norm() + rig.skeleton.shoulder_half_width +
                       rig.bone(Bone::left_upper_arm).radius + 0.10;
  // The state an interaction changes, to try it again from the same start.
  struct Saved {
    ScriptBuilder b;
    Rng rng;
    bool held;
    Pose obj_world;
    std::array<std::optional<Pose>, 2> hio;
    int carrier;
    double spin;
    ClipSpec spec;
  };
  auto save = [&] { return Saved{b, rng, c.held, c.obj_world, c.hio, c.carrier, c.spin, c.spec}; };
  auto restore = [&](const Saved& v) {
    b = v.b;
    rng = v.rng;
    c.held = v.held;
    c.obj_world = v.obj_world;
    c.hio = v.hio;
    c.carrier = v.carrier;
    c.spin = v.spin;
    c.spec = v.spec;
  };
  for (int i = 0; i < opts.interactions; ++i) {
    // Each interaction (with the walk to it) is checked on a 30 Hz grid for interpenetration
    // and tried again with more room (4 cm at the object, 10 cm round it), up to five times,
    // as simulate_clip re-plans a clip; the best try is kept.
    const Saved start = save();
    std::optional<Saved> best;
    double best_pen = 1e9;
    for (int attempt = 0; attempt < 5; ++attempt) {
      if (attempt > 0) restore(start);
      const double t0 = b.now();
      c.slack = 0.04 * attempt;
      const double keep = keep0 + 0.10 * attempt;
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
        const Vector3d target(stance.position.x(), stance.position.y(), yaw_of(stance));
        walk_around(b, target, c.obj_world.position.head<2>(), keep, 0.6);
        b.hold(0.2);
        mv.perform(c);
      }
      b.hold(rng.uniform(0.5, 1.5));
      ScriptBuilder probe = b;
      const double pen = script_penetration(probe.finish(0.0), obj, t0, b.now());
      if (pen < best_pen) {
        best_pen = pen;
        best = save();
      }
      if (pen < kReplanPenetration) break;
    }
    restore(*best);
  }
  return b.finish(0.5);
}

}  // namespace

SynthClip simulate_continuous(const ContinuousOptions& opts, int k) {
  ClipSpec spec;
  const Script s = plan_continuous(opts, k, spec);
  const RigConfig& rig = s.rig;
  const std::string& object = spec.object;
  const ObjectModel& obj = object_model(object);
  SynthClip clip;
  clip.spec = spec;
  const int n = static_cast<int>(std::floor(s.duration * spec.rate)) + 1;
  for (int i = 0; i < n; ++i) clip.truth.push_back(solve(s, i / spec.rate));
  for (const FrameTruth& f : clip.truth) {
    clip.max_penetration = std::max(clip.max_penetration, body_penetration(rig, obj, f));
    clip.max_grip_miss = std::max(clip.max_grip_miss, f.grip_miss);
  }
  replay::Session& ses = clip.session;
  ses.format_version = replay::kSessionFormatVersion;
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
    replay::Annotation a;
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

}  // namespace bisector::synth
