// The feature engine: a RigFrame -> world samples -> culled sites + shell -> IBS (qhull) ->
// ridge weights (eq. 1-3) -> V^r for the five levels -> PFH of the IBS.
//
// Culling bound (docs/features.md): a Voronoi ridge between sites s and t lies on their
// bisector plane, so every point of it is at least |s - t| / 2 >= nn(s) / 2 from its sites,
// nn(s) being the distance from s to the nearest site of the other kind. Removing s only
// changes the diagram inside s's old cell, where the same bound holds. So a site with
// nn(s) >= 2 D (1 - cull_weight^(1/n)) can only take part in ridges whose w_distance is at
// most cull_weight: it is left out. Body sites use the exact nn (k-d tree over the object
// samples); object sites a lower bound (distance to the bone axes minus the radii).
#include <bisector/pipeline/feature.h>

#include <bisector/pipeline/pfh.h>

#include <Eigen/Geometry>

#include <chrono>
#include <cmath>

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

  Impl(const RigConfig& r, const PipelineConfig& c, std::shared_ptr<const ObjectModel> o)
      : rig(r), cfg(c), body(r, c.sampling, c.ibs.jitter), object(std::move(o)) {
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

  // Cull.
  const FeatureConfig& fc = cfg.feature;
  const double n_exp = fc.distance_exponent;
  double keep_below = std::numeric_limits<double>::infinity();
  if (cfg.ibs.cull && cfg.ibs.cull_weight > 0.0)
    keep_below = 2.0 * out.D * (1.0 - std::pow(std::min(cfg.ibs.cull_weight, 1.0), 1.0 / n_exp));
  std::vector<int> body_keep, object_keep;
  body_keep.reserve(out.body_world.size());
  object_keep.reserve(out.object_world.size());
  const Eigen::Vector3d oc = ro * object->centre() + to;
  const double orad = object->radius();
  struct Axis {
    Eigen::Vector3d a, dir;
    double length, radius;
  };
  std::array<Axis, kBoneCount> axes;
  const double slack = std::sqrt(3.0) * cfg.ibs.jitter;  // samples sit up to this off the cylinder
  for (int b = 0; b < kBoneCount; ++b) {
    const Bone bone = static_cast<Bone>(b);
    const BoneSpec& spec = rig.bones[b];
    axes[b] = {frame.bones[b].position,
               frame.bones[b].orientation.normalized() * Eigen::Vector3d::UnitY(), spec.length,
               spec.radius + slack};
    const size_t k0 = body.bone_begin(bone), k1 = body.bone_end(bone);
    if (!std::isfinite(keep_below)) {
      for (size_t k = k0; k < k1; ++k) body_keep.push_back(static_cast<int>(k));
      continue;
    }
    // Whole bone at once when its bounding sphere is far from the object's.
    const Eigen::Vector3d bc = axes[b].a + 0.5 * spec.length * axes[b].dir;
    const double brad = std::hypot(0.5 * spec.length, spec.radius) + slack;
    if ((bc - oc).norm() - brad - orad >= keep_below) continue;
    for (size_t k = k0; k < k1; ++k) {
      const Eigen::Vector3d q = ro.transpose() * (out.body_world[k] - to);
      if (object->nearest(q).second < keep_below) body_keep.push_back(static_cast<int>(k));
    }
  }
  for (size_t i = 0; i < out.object_world.size(); ++i) {
    if (!std::isfinite(keep_below)) {
      object_keep.push_back(static_cast<int>(i));
      continue;
    }
    const Eigen::Vector3d& p = out.object_world[i];
    double lb = std::numeric_limits<double>::infinity();
    for (const Axis& ax : axes) {
      const double s = std::clamp((p - ax.a).dot(ax.dir), 0.0, ax.length);
      lb = std::min(lb, (p - (ax.a + s * ax.dir)).norm() - ax.radius);
    }
    if (lb < keep_below) object_keep.push_back(static_cast<int>(i));
  }
  IbsSummary& sum = f.ibs;
  sum.body_sites = static_cast<int>(body_keep.size());
  sum.culled_sites = static_cast<int>(out.body_world.size() - body_keep.size());
  sum.object_sites = static_cast<int>(object_keep.size());
  if (body_keep.empty() || object_keep.empty()) {
    tm.cull = since(t);
    return invalid("empty IBS: the object is too far from the body for any ridge to weigh");
  }
  const int shell_n = std::max(
      cfg.ibs.shell_sites_min,
      static_cast<int>(std::lround(cfg.ibs.shell_sites_fraction *
                                   static_cast<double>(body_keep.size() + object_keep.size()))));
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
  const OrientedPoints pts = sample_ibs(g, out.weights, fc.pfh_samples, cfg.sampling.seed);
  f.pfh = pfh_histogram(pts);
  tm.pfh = since(t);
  f.valid = true;
  tm.total = std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace bisector::pipeline
