// The baselines of the paper's §5.2, on the joints of body_joints() with the torso (pelvis)
// frame as the root:
//   POS        joints in the root frame; sum over joints of the Euclidean distance.
//   RELA-COOR  object centre and joints in the root frame; Euclidean distance.
//   RELA-DIS   pairwise distances of the joints and the object centre; L1 distance.
//   RELA-TRANS relative SE(3) of every pair of local frames (14 bones + the object),
//              flattened (Vemulapalli et al. 2014, adapted as the paper does); squared L2.
// The object centre is the object pose's origin (the object frame of the rig).
#include "methods_internal.h"

#include <cmath>

namespace bisector::recognizer::detail {
namespace {

enum class Kind { pos, rela_coor, rela_dis, rela_trans };
constexpr int kPoints = kJointCount + 1;  // joints + object centre
constexpr int kFrames = kBoneCount + 1;   // bones + object

class BaselineMethod final : public FeatureMethod {
 public:
  BaselineMethod(std::string name, Kind kind) : name_(std::move(name)), kind_(kind) {
    switch (kind_) {
      case Kind::pos:
        dim_ = 3 * kJointCount;
        break;
      case Kind::rela_coor:
        dim_ = 3 * kPoints;
        break;
      case Kind::rela_dis:
        dim_ = kPoints * (kPoints - 1) / 2;
        break;
      case Kind::rela_trans:
        dim_ = 12 * kFrames * (kFrames - 1) / 2;
        break;
    }
  }
  std::string name() const override { return name_; }
  int version() const override { return 1; }
  std::string params() const override {
    return "joints=19 root=torso object_centre=object_origin keyframes=own>rel:" +
           std::to_string(kRelativeKeyframeThreshold);
  }
  bool uses_ibs() const override { return false; }
  int dim() const override { return dim_; }

  MethodFrame compute(const RigFrame& frame, const RigConfig& rig,
                      const pipeline::FrameFeature*) const override {
    MethodFrame out;
    if (!frame.body_valid()) return out;
    if (kind_ != Kind::pos && !frame.object_valid) return out;
    for (const auto& b : frame.bones)
      if (!b.finite()) return out;
    if (kind_ != Kind::pos && !frame.object.finite()) return out;
    const auto joints = body_joints(frame, rig);
    const Pose root_inv = frame.bone(Bone::torso).inverse();
    out.flat.reserve(dim_);
    auto push3 = [&](const Eigen::Vector3d& p) {
      for (int c = 0; c < 3; ++c) out.flat.push_back(static_cast<float>(p[c]));
    };
    switch (kind_) {
      case Kind::pos:
        for (const auto& j : joints) push3(root_inv.apply(j));
        break;
      case Kind::rela_coor:
        push3(root_inv.apply(frame.object.position));
        for (const auto& j : joints) push3(root_inv.apply(j));
        break;
      case Kind::rela_dis: {
        std::array<Eigen::Vector3d, kPoints> p;
        std::copy(joints.begin(), joints.end(), p.begin());
        p[kJointCount] = frame.object.position;
        for (int a = 0; a < kPoints; ++a)
          for (int b = a + 1; b < kPoints; ++b)
            out.flat.push_back(static_cast<float>((p[a] - p[b]).norm()));
        break;
      }
      case Kind::rela_trans: {
        std::array<Pose, kFrames> f;
        std::copy(frame.bones.begin(), frame.bones.end(), f.begin());
        f[kBoneCount] = frame.object;
        for (int a = 0; a < kFrames; ++a) {
          const Pose inv = f[a].inverse();
          for (int b = a + 1; b < kFrames; ++b) {
            const Pose rel = inv * f[b];  // frame b in frame a's coordinates
            const Eigen::Matrix3d r = rel.orientation.toRotationMatrix();
            for (int i = 0; i < 3; ++i)
              for (int k = 0; k < 3; ++k) out.flat.push_back(static_cast<float>(r(i, k)));
            push3(rel.position);
          }
        }
        break;
      }
    }
    out.valid = true;
    return out;
  }

  double distance(const float* a, const float* b) const override {
    switch (kind_) {
      case Kind::pos: {
        double s = 0.0;
        for (int j = 0; j < dim_; j += 3) {
          const double dx = a[j] - b[j], dy = a[j + 1] - b[j + 1], dz = a[j + 2] - b[j + 2];
          s += std::sqrt(dx * dx + dy * dy + dz * dz);
        }
        return s;
      }
      case Kind::rela_coor:
        return std::sqrt(squared(a, b));
      case Kind::rela_dis: {
        double s = 0.0;
        for (int k = 0; k < dim_; ++k) s += std::fabs(a[k] - b[k]);
        return s;
      }
      case Kind::rela_trans:
        return squared(a, b);
    }
    return 0.0;
  }

  // Sums of Euclidean norms, Euclidean, L1: metrics; RELA-TRANS's squared distance is not.
  bool distance_is_metric() const override { return kind_ != Kind::rela_trans; }
  double box_lower_bound(const float* q, const float* lo, const float* hi) const override {
    auto gap = [&](int k) -> double {
      return q[k] < lo[k] ? lo[k] - q[k] : (q[k] > hi[k] ? q[k] - hi[k] : 0.0);
    };
    double s = 0.0;
    switch (kind_) {
      case Kind::pos:
        for (int j = 0; j < dim_; j += 3) {
          const double x = gap(j), y = gap(j + 1), z = gap(j + 2);
          s += std::sqrt(x * x + y * y + z * z);
        }
        return s;
      case Kind::rela_coor:
        for (int k = 0; k < dim_; ++k) s += gap(k) * gap(k);
        return std::sqrt(s);
      case Kind::rela_dis:
        for (int k = 0; k < dim_; ++k) s += gap(k);
        return s;
      case Kind::rela_trans:
        for (int k = 0; k < dim_; ++k) s += gap(k) * gap(k);
        return s;
    }
    return 0.0;
  }
  double keyframe_distance(const float* a, const float* b) const override { return distance(a, b); }
  ThresholdMode keyframe_mode() const override { return ThresholdMode::relative; }
  double keyframe_threshold() const override { return kRelativeKeyframeThreshold; }

 private:
  double squared(const float* a, const float* b) const {
    double s = 0.0;
    for (int k = 0; k < dim_; ++k) {
      const double d = a[k] - b[k];
      s += d * d;
    }
    return s;
  }
  std::string name_;
  Kind kind_;
  int dim_ = 0;
};

}  // namespace

std::unique_ptr<FeatureMethod> make_baseline_method(std::string_view name, const PipelineConfig&) {
  if (name == "pos") return std::make_unique<BaselineMethod>("pos", Kind::pos);
  if (name == "rela_coor") return std::make_unique<BaselineMethod>("rela_coor", Kind::rela_coor);
  if (name == "rela_dis") return std::make_unique<BaselineMethod>("rela_dis", Kind::rela_dis);
  if (name == "rela_trans") return std::make_unique<BaselineMethod>("rela_trans", Kind::rela_trans);
  return nullptr;
}

}  // namespace bisector::recognizer::detail
