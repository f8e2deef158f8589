// Our methods: MULTI+PFH (eq. 5), MULTI (eq. 4) and PFH alone, as weighted L1 distances
// over a flat state vector [V^1..V^N, pfh]. The weights are read off the pipeline's own
// d_multi / d_pfh / frame_distance on unit vectors, so the DTW cost is exactly eq. 5 (tests
// check this on random features) while the hot loop stays a plain weighted L1.
#include "methods_internal.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace bisector::recognizer::detail {
namespace {

enum class Parts { multi, pfh, both, both_rel };

class IbsMethod final : public FeatureMethod {
 public:
  IbsMethod(std::string name, Parts parts, const PipelineConfig& cfg)
      : name_(std::move(name)), parts_(parts), cfg_(cfg) {
    levels_ = std::clamp(cfg.feature.levels, 1, pipeline::kLevelCount);
    if (parts_ != Parts::pfh)
      for (int r = 0; r < levels_; ++r) multi_dim_ += pipeline::kLevelSizes[r];
    dim_ = multi_dim_ + (parts_ != Parts::multi ? pipeline::kPfhBins : 0) + (parts_ == Parts::both_rel ? 3 : 0);
    derive_weights();
  }

  std::string name() const override { return name_; }
  int version() const override { return 1; }
  std::string params() const override {
    std::ostringstream s;
    const auto& f = cfg_.feature;
    s << "levels=" << levels_ << " normalisation=" << f.normalisation
      << " distance_exponent=" << f.distance_exponent << " angle_limit_deg=" << f.angle_limit_deg
      << " w1=" << f.w1 << " w2=" << f.w2 << " pfh_samples=" << f.pfh_samples
      << " body_samples_per_m2=" << cfg_.sampling.body_samples_per_m2
      << " object_samples=" << cfg_.sampling.object_samples << " seed=" << cfg_.sampling.seed
      << " keyframes=" << (parts_ == Parts::pfh ? "d_pfh" : "d_multi")
      << (parts_ == Parts::both_rel ? " rel_weight=" + std::to_string(kPositionWeight) : std::string())
      << (keyframe_mode() == ThresholdMode::absolute ? ">" : ">rel:") << keyframe_threshold();
    return s.str();
  }
  bool uses_ibs() const override { return true; }
  int dim() const override { return dim_; }

  MethodFrame compute(const RigFrame&, const RigConfig&,
                      const pipeline::FrameFeature* ibs) const override {
    MethodFrame out;
    if (!ibs) return out;
    out.valid = ibs->valid && (parts_ != Parts::both_rel || ibs->object_in_body_valid);
    out.ibs = *ibs;
    if (out.valid) out.flat = flatten(*ibs);
    return out;
  }

  double distance(const float* a, const float* b) const override {
    return weighted_l1(dist_w_.data(), a, b);
  }
  bool distance_is_metric() const override { return true; }  // weighted L1, weights >= 0
  double box_lower_bound(const float* q, const float* lo, const float* hi) const override {
    double s = 0.0;
    for (int k = 0; k < dim_; ++k) {
      const float gap = q[k] < lo[k] ? lo[k] - q[k] : (q[k] > hi[k] ? q[k] - hi[k] : 0.0f);
      s += dist_w_[k] * gap;
    }
    return s;
  }
  double keyframe_distance(const float* a, const float* b) const override {
    return weighted_l1(kf_w_.data(), a, b);
  }
  ThresholdMode keyframe_mode() const override {
    return parts_ == Parts::pfh ? ThresholdMode::relative : ThresholdMode::absolute;
  }
  double keyframe_threshold() const override {
    return parts_ == Parts::pfh ? kRelativeKeyframeThreshold : cfg_.keyframes.threshold;
  }

 protected:
  std::vector<float> flatten(const pipeline::FrameFeature& f) const override {
    std::vector<float> v(dim_, 0.0f);
    int k = 0;
    if (parts_ != Parts::pfh)
      for (int r = 0; r < levels_; ++r) {
        const int n = pipeline::kLevelSizes[r];
        if (static_cast<int>(f.V[r].size()) == n)
          std::copy(f.V[r].begin(), f.V[r].end(), v.begin() + k);
        k += n;
      }
    if (parts_ != Parts::multi) std::copy(f.pfh.begin(), f.pfh.end(), v.begin() + k);
    if (parts_ == Parts::both_rel) {
      k += pipeline::kPfhBins;
      std::copy(f.object_in_body.begin(), f.object_in_body.end(), v.begin() + k);
    }
    return v;
  }

 private:
  double weighted_l1(const double* w, const float* a, const float* b) const {
    double s = 0.0;
    for (int k = 0; k < dim_; ++k) s += w[k] * std::fabs(a[k] - b[k]);
    return s;
  }

  // One unit feature per dimension through the pipeline's distance functions.
  void derive_weights() {
    pipeline::FrameFeature zero;
    zero.valid = true;
    for (int r = 0; r < pipeline::kLevelCount; ++r) zero.V[r].assign(pipeline::kLevelSizes[r], 0);
    dist_w_.assign(dim_, 0.0);
    kf_w_.assign(dim_, 0.0);
    int k = 0;
    if (parts_ != Parts::pfh)
      for (int r = 0; r < levels_; ++r)
        for (int i = 0; i < pipeline::kLevelSizes[r]; ++i, ++k) {
          pipeline::FrameFeature e = zero;
          e.V[r][i] = 1.0f;
          const double dm = pipeline::d_multi(zero, e, cfg_.feature);
          dist_w_[k] = parts_ == Parts::both || parts_ == Parts::both_rel ? pipeline::paper_frame_distance(zero, e, cfg_.feature) : dm;
          kf_w_[k] = dm;
        }
    if (parts_ != Parts::multi)
      for (int i = 0; i < pipeline::kPfhBins; ++i, ++k) {
        pipeline::FrameFeature e = zero;
        e.pfh[i] = 1.0f;
        const double dp = pipeline::d_pfh(zero, e);
        dist_w_[k] = parts_ == Parts::both || parts_ == Parts::both_rel ? pipeline::paper_frame_distance(zero, e, cfg_.feature) : dp;
        kf_w_[k] = parts_ == Parts::pfh ? dp : 0.0;  // ours: key-frames on d_multi only (§4.1)
      }
    if (parts_ == Parts::both_rel)
      // multi_pfh_rel: eq. 5 + kPositionWeight * d_pos (methods.h). Key-frames: d_multi only.
      for (int i = 0; i < 3; ++i, ++k) dist_w_[k] = kPositionWeight;
  }

  std::string name_;
  Parts parts_;
  PipelineConfig cfg_;
  int levels_ = 4;
  int multi_dim_ = 0;
  int dim_ = 0;
  std::vector<double> dist_w_, kf_w_;
};

}  // namespace

std::unique_ptr<FeatureMethod> make_ibs_method(std::string_view name, const PipelineConfig& cfg) {
  if (name == "multi_pfh") return std::make_unique<IbsMethod>("multi_pfh", Parts::both, cfg);
  if (name == "multi") return std::make_unique<IbsMethod>("multi", Parts::multi, cfg);
  if (name == "pfh") return std::make_unique<IbsMethod>("pfh", Parts::pfh, cfg);
  if (name == "multi_pfh_rel") return std::make_unique<IbsMethod>("multi_pfh_rel", Parts::both_rel, cfg);
  return nullptr;
}

}  // namespace bisector::recognizer::detail
