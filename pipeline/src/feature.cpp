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
#include <limits>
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

/// A bone's axis for the cull bounds: from `a` along `dir` for `length`, samples within `radius`.
struct Axis {
  Eigen::Vector3d a, dir;
  double length = 0.0, radius = 0.0;
};

/// One frame's object transform and the bounds culling works with (see the top of the file).
struct CullGeometry {
  Eigen::Matrix3d ro;  ///< object -> world
  Eigen::Vector3d to;
  Eigen::Vector3d oc;  ///< the object's bounding sphere, world
  double orad = 0.0;
  std::array<Axis, kBoneCount> axes;
  std::array<Eigen::Matrix3d, kBoneCount> rot;
  std::array<double, kBoneCount> bone_gap;  ///< lower bound on its samples' distance to the object
  std::vector<double> nn;  ///< per body sample, its distance to the nearest object sample (< 0: not yet)
  bool culling = false;
  double cull_limit = 0.0;  ///< rad, the angle limit (at most 90 degrees)
  double keep_below = std::numeric_limits<double>::infinity();  ///< sites with nn at or over it are left out
};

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

  // The stages of run(), in order; those returning a string return why the frame has no
  // feature (empty: go on).
  std::string pose_problems(const RigFrame& frame) const;
  std::string transform(const RigFrame& frame, FrameIbs& out, CullGeometry& g) const;
  void cull_bounds(const RigFrame& frame, CullGeometry& g) const;
  double nearest(const FrameIbs& out, CullGeometry& g, size_t k) const;
  double closest_pair(const FrameIbs& out, CullGeometry& g) const;
  bool bone_solid(const FrameIbs& out, const CullGeometry& g, int b) const;
  bool body_sample_seen(const FrameIbs& out, CullGeometry& g, int b, size_t k, bool solid) const;
  std::vector<int> keep_body(const FrameIbs& out, CullGeometry& g) const;
  bool object_sample_seen(const FrameIbs& out, const CullGeometry& g, size_t i) const;
  std::vector<int> keep_object(const FrameIbs& out, const CullGeometry& g) const;
  void build_sites(FrameIbs& out, const std::vector<int>& body_keep, const std::vector<int>& object_keep) const;
  std::string weigh(FrameIbs& out) const;
  void shape_terms(const RigFrame& frame, FrameIbs& out) const;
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
  if (auto why = pose_problems(frame); !why.empty()) return invalid(std::move(why));

  CullGeometry g;
  const std::string no_extent = transform(frame, out, g);
  tm.transform = since(t);
  if (!no_extent.empty()) return invalid(no_extent);

  // Cull (see the top of the file).
  cull_bounds(frame, g);
  const double d_min = closest_pair(out, g);
  // No ridge can weigh anything when even the closest pair's bound, (1 - d_min / 2D)^n, is
  // negligible (kMinBestWeight): an object metres away. Before the far shell (issue 13) the
  // shell cut such ridges off; now they would be kept with weights of 1e-30 and normalised
  // into a feature made of rounding.
  const double n_exp = cfg.feature.distance_exponent;
  const double best_possible = 0.5 * d_min < out.D ? std::pow(1.0 - 0.5 * d_min / out.D, n_exp) : 0.0;
  if (!(best_possible > kMinBestWeight)) {
    tm.cull = since(t);
    return invalid(fmt::format("empty IBS: the object is {:.2f} m from the body, too far for any ridge to weigh",
                               d_min));
  }
  // Sites whose every ridge has w_distance below cull_weight times the frame's best possible,
  // (1 - d_min / 2D)^n, are left out: those with nn >= keep_below.
  if (g.culling)
    g.keep_below = 2.0 * out.D - std::pow(std::min(cfg.ibs.cull_weight, 1.0), 1.0 / n_exp) *
                                     (2.0 * out.D - d_min);
  const std::vector<int> body_keep = keep_body(out, g);
  const std::vector<int> object_keep = keep_object(out, g);
  IbsSummary& sum = f.ibs;
  sum.body_sites = static_cast<int>(body_keep.size());
  sum.culled_sites = static_cast<int>(out.body_world.size() - body_keep.size());
  sum.object_sites = static_cast<int>(object_keep.size());
  if (body_keep.empty() || object_keep.empty()) {
    tm.cull = since(t);
    return invalid("empty IBS: the object is too far from the body for any ridge to weigh");
  }
  build_sites(out, body_keep, object_keep);
  tm.cull = since(t);

  // The IBS.
  auto ibs = compute_ibs(out.sites);
  tm.qhull = ibs ? ibs->qhull_seconds : since(t);
  tm.ridge_walk = ibs ? ibs->walk_seconds : 0.0;
  t = Clock::now();
  if (!ibs) return invalid(ibs.error().to_string());
  out.ibs = std::move(ibs).value();
  sum.ridges = static_cast<int>(out.ibs.ridges.size());

  // Weights (eq. 1-3) and V^r.
  const std::string unweighted = weigh(out);
  tm.weights = since(t);
  if (!unweighted.empty()) return invalid(unweighted);

  shape_terms(frame, out);
  tm.pfh = since(t);
  f.valid = true;
  tm.total = std::chrono::duration<double>(Clock::now() - start).count();
}

std::string FeatureEngine::Impl::pose_problems(const RigFrame& frame) const {
  for (int b = 0; b < kBoneCount; ++b) {
    if (!frame.bone_valid[b]) return "bone " + std::string(kBoneNames[b]) + " is not valid";
    if (auto p = pose_problem(frame.bones[b]); !p.empty()) return "bone " + std::string(kBoneNames[b]) + " pose " + p;
  }
  if (!object) return "no object: the rig has none";
  if (!frame.object_valid) return "the object pose is not valid";
  if (auto p = pose_problem(frame.object); !p.empty()) return "the object pose " + p;
  return {};
}

// The samples to world coordinates, the scene's box and D (half its diagonal).
std::string FeatureEngine::Impl::transform(const RigFrame& frame, FrameIbs& out, CullGeometry& g) const {
  body.transform(frame, out.body_world);
  g.ro = frame.object.orientation.normalized().toRotationMatrix();
  g.to = frame.object.position;
  const auto& os = object->samples();
  out.object_world.resize(os.size());
  for (size_t i = 0; i < os.size(); ++i) out.object_world[i] = g.ro * os[i] + g.to;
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
  out.D = 0.5 * (hi - lo).norm();
  if (!(out.D > 0.0) || !std::isfinite(out.D)) return "the scene has no extent";
  return {};
}

void FeatureEngine::Impl::cull_bounds(const RigFrame& frame, CullGeometry& g) const {
  g.culling = cfg.ibs.cull && cfg.ibs.cull_weight > 0.0;
  // A ridge whose angle theta reaches the limit weighs nothing (eq. 2); no ridge has theta
  // >= 90 degrees (cos theta = |s - t| / 2d > 0).
  g.cull_limit = std::min(cfg.feature.angle_limit_deg, 90.0) * M_PI / 180.0;
  g.oc = g.ro * object->centre() + g.to;
  g.orad = object->radius();
  const double slack = std::sqrt(3.0) * cfg.ibs.jitter;  // samples sit up to this off the cylinder
  for (int b = 0; b < kBoneCount; ++b) {
    const BoneSpec& spec = rig.bones[b];
    g.rot[b] = frame.bones[b].orientation.normalized().toRotationMatrix();
    g.axes[b] = {frame.bones[b].position, g.rot[b].col(1), spec.length, spec.radius + slack};
    const Eigen::Vector3d bc = g.axes[b].a + 0.5 * spec.length * g.axes[b].dir;
    g.bone_gap[b] = (bc - g.oc).norm() - std::hypot(0.5 * spec.length, spec.radius) - slack - g.orad;
  }
}

// Body sample k's distance to the nearest object sample (k-d tree, object coordinates), once.
double FeatureEngine::Impl::nearest(const FrameIbs& out, CullGeometry& g, size_t k) const {
  if (g.nn.empty()) g.nn.assign(out.body_world.size(), -1.0);
  if (g.nn[k] < 0.0) g.nn[k] = object->nearest(g.ro.transpose() * (out.body_world[k] - g.to)).second;
  return g.nn[k];
}

// d_min, the closest body-object pair's distance, visiting first the bones that may hold it: it
// bounds every ridge, d >= d_min / 2.
double FeatureEngine::Impl::closest_pair(const FrameIbs& out, CullGeometry& g) const {
  std::array<int, kBoneCount> by_gap;
  std::iota(by_gap.begin(), by_gap.end(), 0);
  std::sort(by_gap.begin(), by_gap.end(), [&](int x, int y) { return g.bone_gap[x] < g.bone_gap[y]; });
  double d_min = std::numeric_limits<double>::infinity();
  for (int b : by_gap) {
    if (g.bone_gap[b] >= d_min) break;
    const Bone bone = static_cast<Bone>(b);
    for (size_t k = body.bone_begin(bone); k < body.bone_end(bone); ++k) d_min = std::min(d_min, nearest(out, g, k));
  }
  return d_min;
}

// Solid cones hold when no object sample is in the bone's solid zone (body_model.h).
bool FeatureEngine::Impl::bone_solid(const FrameIbs& out, const CullGeometry& g, int b) const {
  const Axis& ax = g.axes[b];
  const double m = body.solid_margin(static_cast<Bone>(b)) + 1e-6, R = rig.bones[b].radius + m;
  const double y0 = -R, y1 = ax.length + R;
  const Eigen::Vector3d zc = ax.a + 0.5 * (y0 + y1) * ax.dir;
  if (!((zc - g.oc).norm() < std::hypot(0.5 * (y1 - y0), R) + g.orad)) return true;
  for (const Eigen::Vector3d& p : out.object_world) {
    const Eigen::Vector3d v = p - ax.a;
    const double y = v.dot(ax.dir);
    if (y > y0 && y < y1 && (v - y * ax.dir).squaredNorm() < R * R) return false;
  }
  return true;
}

// Whether body sample k (of bone b) is near enough, and its widened free cone sees an object
// sample ball.
bool FeatureEngine::Impl::body_sample_seen(const FrameIbs& out, CullGeometry& g, int b, size_t k, bool solid) const {
  const double d = nearest(out, g, k);
  if (!(d < g.keep_below)) return false;
  const int level = free_cone_level(0.5 * d);
  if (level < 0) return true;
  const FreeCone& fcone = body.free_cone(k, level, solid);
  if (fcone.half_angle < 0.0f) return false;
  const double half = fcone.half_angle + g.cull_limit;
  if (half >= M_PI) return true;
  const Eigen::Matrix3d to_object = g.ro.transpose() * g.rot[b];  // bone -> object coordinates
  const Eigen::Vector3d q = g.ro.transpose() * (out.body_world[k] - g.to);
  const Cone cone(q, to_object * fcone.axis.cast<double>(), half);
  auto near_and_seen = [&](const ObjectModel::Ball& ball) {
    return (ball.centre - q).norm() - ball.radius < g.keep_below && cone.meets(ball.centre, ball.radius);
  };
  if (!cone.meets(object->centre(), g.orad)) return false;
  for (const ObjectModel::Ball& coarse : object->sample_balls()) {
    if (!near_and_seen(coarse)) continue;
    for (int fb = coarse.first; fb < coarse.first + coarse.count; ++fb)
      if (near_and_seen(object->fine_balls()[fb])) return true;
  }
  return false;
}

std::vector<int> FeatureEngine::Impl::keep_body(const FrameIbs& out, CullGeometry& g) const {
  std::vector<int> keep;
  keep.reserve(out.body_world.size());
  for (int b = 0; b < kBoneCount; ++b) {
    const Bone bone = static_cast<Bone>(b);
    const size_t k0 = body.bone_begin(bone), k1 = body.bone_end(bone);
    if (!g.culling) {
      for (size_t k = k0; k < k1; ++k) keep.push_back(static_cast<int>(k));
      continue;
    }
    if (g.bone_gap[b] >= g.keep_below) continue;  // the whole bone is too far
    const bool solid = bone_solid(out, g, b);
    for (size_t k = k0; k < k1; ++k)
      if (body_sample_seen(out, g, b, k, solid)) keep.push_back(static_cast<int>(k));
  }
  return keep;
}

// Whether object sample i is near enough to a bone (its distance to the bone axes minus the
// radii, a lower bound), and its widened free cone sees a body patch.
bool FeatureEngine::Impl::object_sample_seen(const FrameIbs& out, const CullGeometry& g, size_t i) const {
  const Eigen::Vector3d& p = out.object_world[i];
  double lb = std::numeric_limits<double>::infinity();
  for (const Axis& ax : g.axes) {
    const double s = std::clamp((p - ax.a).dot(ax.dir), 0.0, ax.length);
    lb = std::min(lb, (p - (ax.a + s * ax.dir)).norm() - ax.radius);
  }
  if (!(lb < g.keep_below)) return false;
  const int level = free_cone_level(0.5 * lb);
  if (level < 0) return true;
  const FreeCone& fcone = object->free_cone(i, level);
  if (fcone.half_angle < 0.0f) return false;
  const double half = fcone.half_angle + g.cull_limit;
  if (half >= M_PI) return true;
  const Cone cone(p, g.ro * fcone.axis.cast<double>(), half);
  auto near_and_seen = [&](const Eigen::Vector3d& c, double r) {
    return (c - p).norm() - r < g.keep_below && cone.meets(c, r);
  };
  for (int b = 0; b < kBoneCount; ++b) {
    const Bone bone = static_cast<Bone>(b);
    const BodyModel::Ball& bb = body.bone_ball(bone);
    if (!near_and_seen(g.rot[b] * bb.centre + g.axes[b].a, bb.radius)) continue;
    for (const BodyModel::Ball* pb = body.patches_begin(bone); pb != body.patches_end(bone); ++pb)
      if (near_and_seen(g.rot[b] * pb->centre + g.axes[b].a, pb->radius)) return true;
  }
  return false;
}

std::vector<int> FeatureEngine::Impl::keep_object(const FrameIbs& out, const CullGeometry& g) const {
  std::vector<int> keep;
  keep.reserve(out.object_world.size());
  for (size_t i = 0; i < out.object_world.size(); ++i)
    if (!g.culling || object_sample_seen(out, g, i)) keep.push_back(static_cast<int>(i));
  return keep;
}

namespace {

// The points of `all` whose indices are not in `kept` (ascending).
void append_left_out(const std::vector<Eigen::Vector3d>& all, const std::vector<int>& kept,
                     std::vector<Eigen::Vector3d>& out) {
  size_t next = 0;
  for (size_t k = 0; k < all.size(); ++k) {
    if (next < kept.size() && kept[next] == static_cast<int>(k)) {
      ++next;
      continue;
    }
    out.push_back(all[k]);
  }
}

}  // namespace

// qhull's sites: the kept body samples, the kept object samples, the shell; and the culled
// samples, for compute_ibs to cut the kept ridges back to the full diagram's.
void FeatureEngine::Impl::build_sites(FrameIbs& out, const std::vector<int>& body_keep,
                                      const std::vector<int>& object_keep) const {
  // The shell is that of the full scene whatever is culled: ridges touching it are dropped,
  // and a different shell would drop different ones.
  const int shell_n = std::max(
      cfg.ibs.shell_sites_min,
      static_cast<int>(std::lround(
          cfg.ibs.shell_sites_fraction *
          static_cast<double>(out.body_world.size() + out.object_world.size()))));
  const double diag = (out.scene_max - out.scene_min).norm();
  auto shell = fibonacci_shell(0.5 * (out.scene_min + out.scene_max), cfg.ibs.shell_radius_factor * diag, shell_n);
  out.feature.ibs.shell_sites = static_cast<int>(shell.size());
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
  sites.left_out.clear();
  if (body_keep.size() + object_keep.size() < out.body_world.size() + out.object_world.size()) {
    sites.left_out.reserve(out.body_world.size() + out.object_world.size() - body_keep.size() - object_keep.size());
    append_left_out(out.body_world, body_keep, sites.left_out);
    append_left_out(out.object_world, object_keep, sites.left_out);
  }
}

// Each ridge's weight (eq. 1-3) and V^r, the weights per body region at each level.
std::string FeatureEngine::Impl::weigh(FrameIbs& out) const {
  const FeatureConfig& fc = cfg.feature;
  const Ibs& g = out.ibs;
  FrameFeature& f = out.feature;
  const double limit = fc.angle_limit_deg * M_PI / 180.0;
  out.weights.assign(g.ridges.size(), 0.0);
  std::array<std::vector<double>, kLevelCount> acc;
  for (int r = 0; r < kLevelCount; ++r) acc[r].assign(kLevelSizes[r], 0.0);
  double total = 0.0, area = 0.0;
  for (size_t k = 0; k < g.ridges.size(); ++k) {
    const IbsRidge& r = g.ridges[k];
    area += r.area;
    const double wd = r.distance < out.D ? std::pow(1.0 - r.distance / out.D, fc.distance_exponent) : 0.0;
    const Eigen::Vector3d to_object = out.sites.points[r.object_site] - r.centre;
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
  f.ibs.area = area;
  f.ibs.weight = total;
  if (!(total > 0.0)) return "empty IBS: no body-object ridge has weight";
  for (int lv = 0; lv < kLevelCount; ++lv) {
    f.V[lv].resize(kLevelSizes[lv]);
    // Every level partitions the same ridges, so each level's sum is the total weight.
    const double scale = sum_normalisation ? 1.0 / total : 1.0;
    for (int i = 0; i < kLevelSizes[lv]; ++i) f.V[lv][i] = static_cast<float>(acc[lv][i] * scale);
  }
  return {};
}

// The PFH of the IBS, and the object's position in the torso's frame.
void FeatureEngine::Impl::shape_terms(const RigFrame& frame, FrameIbs& out) const {
  const Ibs& g = out.ibs;
  FrameFeature& f = out.feature;
  // Ridges named by their body and object samples, which culling does not renumber.
  std::vector<uint64_t> keys(g.ridges.size());
  for (size_t k = 0; k < g.ridges.size(); ++k)
    keys[k] = (static_cast<uint64_t>(out.site_sample[g.ridges[k].body_site]) << 32) |
              static_cast<uint32_t>(out.site_sample[g.ridges[k].object_site]);
  const OrientedPoints pts = sample_ibs(g, out.weights, cfg.feature.pfh_samples, cfg.sampling.seed, &keys);
  f.pfh = pfh_histogram(pts);
  const Eigen::Vector3d c = frame.bone(Bone::torso).inverse().apply(frame.object.apply(object_centre));
  const double size = body_size(rig);
  for (int i = 0; i < 3; ++i) f.object_in_body[i] = static_cast<float>(c[i] / size);
  f.object_in_body_valid = c.allFinite() && size > 0;
}

}  // namespace bisector::pipeline
