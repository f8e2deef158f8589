// The feature engine: a RigFrame -> world samples -> culled sites + shell -> IBS (qhull) ->
// ridge weights (eq. 1-3) -> V^r for the five levels -> PFH of the IBS.
//
// Culling (docs/features.md, "Culling"): a sample is left out of qhull's input when none of
// its ridges can weigh anything:
//  - distance: a Voronoi ridge between sites s and t lies on their bisector plane, so each of
//    its points is at least |s - t| / 2 >= nn(s) / 2 from its sites (nn(s): the distance to
//    the nearest sample of the other kind; exact for body samples, a k-d tree over the object
//    samples; a lower bound for object samples, the distance to the bone axes minus the
//    radii). Sites whose best possible w_distance is below cull_weight times the frame's best
//    possible, (1 - d_min / 2D)^n, are left out;
//  - direction: a ridge's centre c has an empty ball around it touching both sites, so
//    (c - s) / |c - s| lies in s's free cone (object_model.h, body_model.h), and a ridge with
//    w_angle > 0 has its partner within the angle limit of that direction: sites whose
//    widened cone sees none of the other side's sample balls are left out.
// The left-out samples go to compute_ibs, which cuts every kept ridge back to the full
// diagram's; the shell is always the full scene's. So culling drops only ridges of left-out
// samples, which weigh nothing or next to nothing.
#include <bisector/pipeline/feature.h>

#include <bisector/pipeline/pfh.h>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

namespace bisector::pipeline {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point& t) {
  const auto now = Clock::now();
  const double s = std::chrono::duration<double>(now - t).count();
  t = now;
  return s;
}

std::string pose_problem(const Pose& p) {
  if (!p.finite()) return "is not finite (NaN or infinite)";
  if (!(p.orientation.norm() > 1e-6)) return "has a zero quaternion";
  return {};
}

}  // namespace

struct FeatureEngine::Impl {
  RigConfig rig;
  PipelineConfig cfg;
  BodyModel body;
  std::shared_ptr<const ObjectModel> object;
  bool sum_normalisation = true;

  Eigen::Vector3d object_centre = Eigen::Vector3d::Zero();  // of the object's samples, object frame

  Impl(const RigConfig& r, const PipelineConfig& c, std::shared_ptr<const ObjectModel> o)
      : rig(r), cfg(c), body(r, c.sampling, c.ibs.jitter), object(std::move(o)) {
    if (object && !object->samples().empty()) {
      Eigen::AlignedBox3d box;
      for (const auto& p : object->samples()) box.extend(p);
      object_centre = box.center();
    }
    if (c.feature.normalisation == "sum")
      sum_normalisation = true;
    else if (c.feature.normalisation == "none")
      sum_normalisation = false;
    else
      throw BisectorError("feature.normalisation must be \"sum\" or \"none\", not \"" +
                          c.feature.normalisation + "\"");
    if (!(c.feature.angle_limit_deg > 0.0))
      throw BisectorError("feature.angle_limit_deg must be positive");
  }

  void run(const RigFrame& frame, FrameIbs& out, FeatureTimings* timings) const;
};

namespace {

std::shared_ptr<const ObjectModel> object_of(const RigConfig& rig, const PipelineConfig& cfg) {
  if (!rig.object) return nullptr;
  auto o = ObjectModel::from_rig(rig, cfg.sampling);
  if (!o) throw BisectorError(o.error());
  return std::make_shared<const ObjectModel>(std::move(o).value());
}

}  // namespace

FeatureEngine::FeatureEngine(const RigConfig& rig, const PipelineConfig& cfg)
    : FeatureEngine(rig, cfg, object_of(rig, cfg)) {}

FeatureEngine::FeatureEngine(const RigConfig& rig, const PipelineConfig& cfg,
                             std::shared_ptr<const ObjectModel> object)
    : impl_(std::make_unique<Impl>(rig, cfg, std::move(object))) {}

FeatureEngine::~FeatureEngine() = default;
FeatureEngine::FeatureEngine(FeatureEngine&&) noexcept = default;
FeatureEngine& FeatureEngine::operator=(FeatureEngine&&) noexcept = default;

const PipelineConfig& FeatureEngine::config() const { return impl_->cfg; }
const BodyModel& FeatureEngine::body() const { return impl_->body; }
const ObjectModel* FeatureEngine::object() const { return impl_->object.get(); }

double body_size(const RigConfig& rig) {
  return rig.bone(Bone::torso).length + rig.bone(Bone::left_thigh).length + rig.bone(Bone::left_shin).length;
}

FrameFeature FeatureEngine::compute(const RigFrame& frame) const { return compute(frame, nullptr); }

FrameFeature FeatureEngine::compute(const RigFrame& frame, FeatureTimings* timings) const {
  FrameIbs out;
  impl_->run(frame, out, timings);
  return std::move(out.feature);
}

FrameIbs FeatureEngine::analyse(const RigFrame& frame) const {
  FrameIbs out;
  impl_->run(frame, out, nullptr);
  return out;
}

void FeatureEngine::Impl::run(const RigFrame& frame, FrameIbs& out, FeatureTimings* timings) const {
  FeatureTimings local;
  FeatureTimings& tm = timings ? *timings : local;
  tm = FeatureTimings{};
  const auto start = Clock::now();
  auto t = start;
  FrameFeature& f = out.feature;
  f.time = frame.time;
  f.frame_no = frame.frame_no;
  auto invalid = [&](std::string why) {
    f.valid = false;
    f.invalid_reason = std::move(why);
    tm.total = std::chrono::duration<double>(Clock::now() - start).count();
  };
  for (int b = 0; b < kBoneCount; ++b) {
    if (!frame.bone_valid[b]) return invalid("bone " + std::string(kBoneNames[b]) + " is not valid");
    if (auto p = pose_problem(frame.bones[b]); !p.empty())
      return invalid("bone " + std::string(kBoneNames[b]) + " pose " + p);
  }
  if (!object) return invalid("no object: the rig has none");
  if (!frame.object_valid) return invalid("the object pose is not valid");
  if (auto p = pose_problem(frame.object); !p.empty()) return invalid("the object pose " + p);

  // Transform.
  body.transform(frame, out.body_world);
  const Eigen::Matrix3d ro = frame.object.orientation.normalized().toRotationMatrix();
  const Eigen::Vector3d to = frame.object.position;
  const auto& os = object->samples();
  out.object_world.resize(os.size());
  for (size_t i = 0; i < os.size(); ++i) out.object_world[i] = ro * os[i] + to;
  Eigen::Vector3d lo = out.body_world[0], hi = lo;
  for (const auto& p : out.body_world) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  for (const auto& p : out.object_world) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  out.scene_min = lo;
  out.scene_max = hi;
  const double diag = (hi - lo).norm();
  out.D = 0.5 * diag;
  tm.transform = since(t);
  if (!(out.D > 0.0) || !std::isfinite(out.D)) return invalid("the scene has no extent");

  // Cull (see the top of the file).
  const FeatureConfig& fc = cfg.feature;
  const double n_exp = fc.distance_exponent;
  const bool culling = cfg.ibs.cull && cfg.ibs.cull_weight > 0.0;
  // A ridge whose angle theta reaches the limit weighs nothing (eq. 2); no ridge has theta
  // >= 90 degrees (cos theta = |s - t| / 2d > 0).
  const double cull_limit = std::min(fc.angle_limit_deg, 90.0) * M_PI / 180.0;
  const Eigen::Vector3d oc = ro * object->centre() + to;
  const double orad = object->radius();
  struct Axis {
    Eigen::Vector3d a, dir;
    double length, radius;
  };
  std::array<Axis, kBoneCount> axes;
  std::array<Eigen::Matrix3d, kBoneCount> rot;
  std::array<double, kBoneCount> bone_gap;  // lower bound on its samples' distance to the object
  const double slack = std::sqrt(3.0) * cfg.ibs.jitter;  // samples sit up to this off the cylinder
  for (int b = 0; b < kBoneCount; ++b) {
    const BoneSpec& spec = rig.bones[b];
    rot[b] = frame.bones[b].orientation.normalized().toRotationMatrix();
    axes[b] = {frame.bones[b].position, rot[b].col(1), spec.length, spec.radius + slack};
    const Eigen::Vector3d bc = axes[b].a + 0.5 * spec.length * axes[b].dir;
    bone_gap[b] = (bc - oc).norm() - std::hypot(0.5 * spec.length, spec.radius) - slack - orad;
  }
  // Each body sample's distance to the nearest object sample (k-d tree, object coordinates),
  // as needed; first for the bones that may hold the closest pair, whose distance d_min
  // bounds every ridge: d >= d_min / 2.
  std::vector<double> nn(out.body_world.size(), -1.0);
  auto nearest = [&](size_t k) {
    if (nn[k] < 0.0) nn[k] = object->nearest(ro.transpose() * (out.body_world[k] - to)).second;
    return nn[k];
  };
  std::array<int, kBoneCount> by_gap;
  std::iota(by_gap.begin(), by_gap.end(), 0);
  std::sort(by_gap.begin(), by_gap.end(), [&](int x, int y) { return bone_gap[x] < bone_gap[y]; });
  double d_min = std::numeric_limits<double>::infinity();
  for (int b : by_gap) {
    if (bone_gap[b] >= d_min) break;
    const Bone bone = static_cast<Bone>(b);
    for (size_t k = body.bone_begin(bone); k < body.bone_end(bone); ++k) d_min = std::min(d_min, nearest(k));
  }
  // No ridge can weigh anything when even the closest pair's bound, (1 - d_min / 2D)^n, is
  // negligible (kMinBestWeight): an object metres away. Before the far shell (issue 13) the
  // shell cut such ridges off; now they would be kept with weights of 1e-30 and normalised
  // into a feature made of rounding.
  const double best_possible =
      0.5 * d_min < out.D ? std::pow(1.0 - 0.5 * d_min / out.D, cfg.feature.distance_exponent) : 0.0;
  if (!(best_possible > kMinBestWeight)) {
    tm.cull = since(t);
    return invalid(fmt::format("empty IBS: the object is {:.2f} m from the body, too far for any ridge to weigh",
                               d_min));
  }
  // Sites whose every ridge has w_distance below cull_weight times the frame's best possible,
  // (1 - d_min / 2D)^n, are left out: those with nn >= keep_below.
  double keep_below = std::numeric_limits<double>::infinity();
  if (culling)
    keep_below = 2.0 * out.D - std::pow(std::min(cfg.ibs.cull_weight, 1.0), 1.0 / n_exp) *
                                   (2.0 * out.D - d_min);
  std::vector<int> body_keep, object_keep;
  body_keep.reserve(out.body_world.size());
  object_keep.reserve(out.object_world.size());
  for (int b = 0; b < kBoneCount; ++b) {
    const Bone bone = static_cast<Bone>(b);
    const size_t k0 = body.bone_begin(bone), k1 = body.bone_end(bone);
    if (!culling) {
      for (size_t k = k0; k < k1; ++k) body_keep.push_back(static_cast<int>(k));
      continue;
    }
    if (bone_gap[b] >= keep_below) continue;  // the whole bone is too far
    const Eigen::Matrix3d to_object = ro.transpose() * rot[b];  // bone -> object coordinates
    // Solid cones hold when no object sample is in the bone's solid zone (body_model.h).
    bool solid = true;
    {
      const double m = body.solid_margin(bone) + 1e-6, R = rig.bones[b].radius + m;
      const double y0 = -R, y1 = axes[b].length + R;
      const Eigen::Vector3d zc = axes[b].a + 0.5 * (y0 + y1) * axes[b].dir;
      if ((zc - oc).norm() < std::hypot(0.5 * (y1 - y0), R) + orad)
        for (const Eigen::Vector3d& p : out.object_world) {
          const Eigen::Vector3d v = p - axes[b].a;
          const double y = v.dot(axes[b].dir);
          if (y > y0 && y < y1 && (v - y * axes[b].dir).squaredNorm() < R * R) {
            solid = false;
            break;
          }
        }
    }
    for (size_t k = k0; k < k1; ++k) {
      const double d = nearest(k);
      if (!(d < keep_below)) continue;
      const int level = free_cone_level(0.5 * d);
      if (level >= 0) {
        const FreeCone& fcone = body.free_cone(k, level, solid);
        if (fcone.half_angle < 0.0f) continue;
        const double half = fcone.half_angle + cull_limit;
        if (half < M_PI) {
          const Eigen::Vector3d q = ro.transpose() * (out.body_world[k] - to);
          const Cone cone(q, to_object * fcone.axis.cast<double>(), half);
          auto near_and_seen = [&](const ObjectModel::Ball& ball) {
            return (ball.centre - q).norm() - ball.radius < keep_below &&
                   cone.meets(ball.centre, ball.radius);
          };
          bool meets = false;
          if (cone.meets(object->centre(), orad))
            for (const ObjectModel::Ball& coarse : object->sample_balls()) {
              if (!near_and_seen(coarse)) continue;
              for (int fb = coarse.first; fb < coarse.first + coarse.count && !meets; ++fb)
                meets = near_and_seen(object->fine_balls()[fb]);
              if (meets) break;
            }
          if (!meets) continue;
        }
      }
      body_keep.push_back(static_cast<int>(k));
    }
  }
  for (size_t i = 0; i < out.object_world.size(); ++i) {
    if (!culling) {
      object_keep.push_back(static_cast<int>(i));
      continue;
    }
    const Eigen::Vector3d& p = out.object_world[i];
    double lb = std::numeric_limits<double>::infinity();
    for (const Axis& ax : axes) {
      const double s = std::clamp((p - ax.a).dot(ax.dir), 0.0, ax.length);
      lb = std::min(lb, (p - (ax.a + s * ax.dir)).norm() - ax.radius);
    }
    if (!(lb < keep_below)) continue;
    const int level = free_cone_level(0.5 * lb);
    if (level >= 0) {
      const FreeCone& fcone = object->free_cone(i, level);
      if (fcone.half_angle < 0.0f) continue;
      const double half = fcone.half_angle + cull_limit;
      if (half < M_PI) {
        const Cone cone(p, ro * fcone.axis.cast<double>(), half);
        auto near_and_seen = [&](const Eigen::Vector3d& c, double r) {
          return (c - p).norm() - r < keep_below && cone.meets(c, r);
        };
        bool meets = false;
        for (int b = 0; b < kBoneCount && !meets; ++b) {
          const Bone bone = static_cast<Bone>(b);
          const BodyModel::Ball& bb = body.bone_ball(bone);
          if (!near_and_seen(rot[b] * bb.centre + axes[b].a, bb.radius)) continue;
          for (const BodyModel::Ball* pb = body.patches_begin(bone); pb != body.patches_end(bone) && !meets; ++pb)
            meets = near_and_seen(rot[b] * pb->centre + axes[b].a, pb->radius);
        }
        if (!meets) continue;
      }
    }
    object_keep.push_back(static_cast<int>(i));
  }
  IbsSummary& sum = f.ibs;
  sum.body_sites = static_cast<int>(body_keep.size());
  sum.culled_sites = static_cast<int>(out.body_world.size() - body_keep.size());
  sum.object_sites = static_cast<int>(object_keep.size());
  if (body_keep.empty() || object_keep.empty()) {
    tm.cull = since(t);
    return invalid("empty IBS: the object is too far from the body for any ridge to weigh");
  }
  // The shell is that of the full scene whatever is culled: ridges touching it are dropped,
  // and a different shell would drop different ones.
  const int shell_n = std::max(
      cfg.ibs.shell_sites_min,
      static_cast<int>(std::lround(
          cfg.ibs.shell_sites_fraction *
          static_cast<double>(out.body_world.size() + out.object_world.size()))));
  auto shell = fibonacci_shell(0.5 * (lo + hi), cfg.ibs.shell_radius_factor * diag, shell_n);
  sum.shell_sites = static_cast<int>(shell.size());
  IbsSites& sites = out.sites;
  sites.points.clear();
  sites.points.reserve(body_keep.size() + object_keep.size() + shell.size());
  out.site_sample.clear();
  for (int k : body_keep) {
    sites.points.push_back(out.body_world[k]);
    out.site_sample.push_back(k);
  }
  for (int k : object_keep) {
    sites.points.push_back(out.object_world[k]);
    out.site_sample.push_back(k);
  }
  for (const auto& s : shell) {
    sites.points.push_back(s);
    out.site_sample.push_back(-1);
  }
  sites.body = static_cast<int>(body_keep.size());
  sites.object = static_cast<int>(object_keep.size());
  // The culled samples, for compute_ibs to cut the kept ridges back to the full diagram's.
  sites.left_out.clear();
  if (culling) {
    sites.left_out.reserve(out.body_world.size() + out.object_world.size() - body_keep.size() -
                           object_keep.size());
    size_t next = 0;
    for (size_t k = 0; k < out.body_world.size(); ++k) {
      if (next < body_keep.size() && body_keep[next] == static_cast<int>(k)) {
        ++next;
        continue;
      }
      sites.left_out.push_back(out.body_world[k]);
    }
    next = 0;
    for (size_t k = 0; k < out.object_world.size(); ++k) {
      if (next < object_keep.size() && object_keep[next] == static_cast<int>(k)) {
        ++next;
        continue;
      }
      sites.left_out.push_back(out.object_world[k]);
    }
  }
  tm.cull = since(t);

  // The IBS.
  auto ibs = compute_ibs(sites);
  tm.qhull = ibs ? ibs->qhull_seconds : since(t);
  tm.ridge_walk = ibs ? ibs->walk_seconds : 0.0;
  t = Clock::now();
  if (!ibs) return invalid(ibs.error().to_string());
  out.ibs = std::move(ibs).value();
  const Ibs& g = out.ibs;
  sum.ridges = static_cast<int>(g.ridges.size());

  // Weights (eq. 1-3) and V^r.
  const double limit = fc.angle_limit_deg * M_PI / 180.0;
  out.weights.assign(g.ridges.size(), 0.0);
  std::array<std::vector<double>, kLevelCount> acc;
  for (int r = 0; r < kLevelCount; ++r) acc[r].assign(kLevelSizes[r], 0.0);
  double total = 0.0, area = 0.0;
  for (size_t k = 0; k < g.ridges.size(); ++k) {
    const IbsRidge& r = g.ridges[k];
    area += r.area;
    const double wd = r.distance < out.D ? std::pow(1.0 - r.distance / out.D, n_exp) : 0.0;
    const Eigen::Vector3d to_object = sites.points[r.object_site] - r.centre;
    const double len = to_object.norm();
    const double cos_t = len > 0.0 ? std::clamp(r.normal.dot(to_object) / len, -1.0, 1.0) : 1.0;
    const double theta = std::acos(cos_t);
    const double wa = theta < limit ? 1.0 - theta / limit : 0.0;
    const double w = r.area * wd * wa;
    out.weights[k] = w;
    if (!(w > 0.0)) continue;
    total += w;
    const SampleLabels& lab = body.labels(out.site_sample[r.body_site]);
    for (int lv = 0; lv < kLevelCount; ++lv) acc[lv][lab[lv]] += w;
  }
  sum.area = area;
  sum.weight = total;
  if (!(total > 0.0)) {
    tm.weights = since(t);
    return invalid("empty IBS: no body-object ridge has weight");
  }
  for (int lv = 0; lv < kLevelCount; ++lv) {
    f.V[lv].resize(kLevelSizes[lv]);
    // Every level partitions the same ridges, so each level's sum is the total weight.
    const double scale = sum_normalisation ? 1.0 / total : 1.0;
    for (int i = 0; i < kLevelSizes[lv]; ++i) f.V[lv][i] = static_cast<float>(acc[lv][i] * scale);
  }
  tm.weights = since(t);

  // PFH of the IBS.
  // Ridges named by their body and object samples, which culling does not renumber.
  std::vector<uint64_t> keys(g.ridges.size());
  for (size_t k = 0; k < g.ridges.size(); ++k)
    keys[k] = (static_cast<uint64_t>(out.site_sample[g.ridges[k].body_site]) << 32) |
              static_cast<uint32_t>(out.site_sample[g.ridges[k].object_site]);
  const OrientedPoints pts = sample_ibs(g, out.weights, fc.pfh_samples, cfg.sampling.seed, &keys);
  f.pfh = pfh_histogram(pts);
  tm.pfh = since(t);
  {
    const Eigen::Vector3d c = frame.bone(Bone::torso).inverse().apply(frame.object.apply(object_centre));
    const double size = body_size(rig);
    for (int i = 0; i < 3; ++i) f.object_in_body[i] = static_cast<float>(c[i] / size);
    f.object_in_body_valid = c.allFinite() && size > 0;
  }
  f.valid = true;
  tm.total = std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace bisector::pipeline
