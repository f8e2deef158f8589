// Incremental key-frames, key-frame alignment against the stream, and matches into events.
#include <bisector/recognizer/online.h>

#include <bisector/recognizer/keyframes.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

namespace bisector::recognizer {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return kInf;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

}  // namespace

// ---------------------------------------------------------------- OnlineKeyframes

OnlineKeyframes::OnlineKeyframes(const KeyframeConfig& kcfg, const FeatureConfig& fcfg, double window)
    : kcfg_(kcfg), fcfg_(fcfg), window_(window) {}

std::optional<KeyFrame> OnlineKeyframes::push(const pipeline::FrameFeature& f) {
  if (!f.valid) {
    ++invalid_;
    return std::nullopt;
  }
  std::erase_if(recent_, [&](const KeyFrame& k) { return f.time - k.time > window_; });
  for (const KeyFrame& k : recent_)
    if (pipeline::d_multi(f, k.feature, fcfg_) <= kcfg_.threshold) return std::nullopt;
  KeyFrame k{f.time, f.frame_no, f};
  recent_.push_back(k);
  ++count_;
  return k;
}

// ---------------------------------------------------------------- KeyframeAligner

std::vector<double> keyframe_times_of(const Template& t) {
  const size_t m = t.keyframes.size();
  if (t.keyframe_times.size() == m) return t.keyframe_times;
  std::vector<double> tau(m, t.start);
  const double len = t.end > t.start ? t.end - t.start : 0.1 * static_cast<double>(m > 1 ? m - 1 : 0);
  for (size_t i = 1; i < m; ++i) tau[i] = t.start + len * static_cast<double>(i) / static_cast<double>(m - 1);
  return tau;
}

KeyframeAligner::KeyframeAligner(const Template* tpl, const AlignOptions& opts) : tpl_(tpl), opts_(opts) {
  const size_t m = tpl->keyframes.size();
  const std::vector<double> tau = keyframe_times_of(*tpl);
  gap_lo_.assign(m, 0.0);
  gap_hi_.assign(m, 0.0);
  gap_.assign(m, 0.0);
  for (size_t i = 1; i < m; ++i) {
    const double g = std::max(0.0, tau[i] - tau[i - 1]);
    gap_[i] = g;
    gap_lo_[i] = std::max(0.0, g * opts.min_stretch - opts.slack);
    gap_hi_[i] = g * opts.max_stretch + opts.slack;
    max_gap_ = std::max(max_gap_, gap_hi_[i]);
    max_span_ += gap_hi_[i];
  }
  if (m > 0) {
    const bool segment = tpl->end > tpl->start;
    lead_ = segment ? std::max(0.0, tau.front() - tpl->start) : 0.0;
    tail_ = segment ? std::max(0.0, tpl->end - tau.back()) : 0.0;
    span_ = tau.back() - tau.front();
  }
}

double KeyframeAligner::penalty(size_t i, double dt) const {
  if (!(opts_.stretch_penalty > 0.0)) return 0.0;
  // |ln(stream gap / template gap)|, both padded by the slack so that short gaps do not blow up.
  return opts_.stretch_penalty * std::abs(std::log((dt + opts_.slack) / (gap_[i] + opts_.slack)));
}

std::optional<KeyframeAligner::Alignment> KeyframeAligner::push(double time, const std::vector<double>& cost) {
  const size_t m = gap_lo_.size();
  if (m == 0 || cost.size() != m) return std::nullopt;
  while (!cols_.empty() && time - cols_.front().time > max_gap_) cols_.pop_front();
  Column c{time, std::vector<double>(m, kInf), std::vector<double>(m, time)};
  c.D[0] = cost[0];
  for (size_t i = 1; i < m; ++i) {
    double best = kInf, first = time;
    // A zero gap may reuse this very frame for consecutive key-frames.
    if (gap_lo_[i] <= 0.0 && c.D[i - 1] + penalty(i, 0.0) < best)
      best = c.D[i - 1] + penalty(i, 0.0), first = c.first[i - 1];
    for (auto it = cols_.rbegin(); it != cols_.rend(); ++it) {
      const double dt = time - it->time;
      if (dt > gap_hi_[i]) break;  // columns are in time order: older ones are farther still
      if (dt < gap_lo_[i]) continue;
      const double d = it->D[i - 1] + penalty(i, dt);
      if (d < best) best = d, first = it->first[i - 1];
    }
    if (!std::isfinite(best)) break;  // no path reaches key-frame i (nor any later one) here
    c.D[i] = cost[i] + best;
    c.first[i] = first;
  }
  const double total = c.D[m - 1];
  const double first = c.first[m - 1];
  cols_.push_back(std::move(c));
  if (!std::isfinite(total)) return std::nullopt;
  Alignment a;
  a.distance = total / static_cast<double>(m);
  a.first_time = first;
  a.last_time = time;
  double stretch = 1.0;
  if (span_ > 1e-9) stretch = std::clamp((time - first) / span_, opts_.min_stretch, opts_.max_stretch);
  a.start = first - lead_ * stretch;
  a.end = time + tail_ * stretch;
  return a;
}

bool KeyframeAligner::could_improve(double distance, double started_by) const {
  const size_t m = gap_lo_.size();
  if (m < 2 || cols_.empty()) return false;
  const double now = cols_.back().time;
  for (const Column& c : cols_)
    for (size_t i = 0; i + 1 < m; ++i)
      if (c.first[i] <= started_by && now - c.time <= gap_hi_[i + 1] &&
          c.D[i] / static_cast<double>(m) < distance)
        return true;
  return false;
}

double aligned_distance(const Template& tpl, const std::vector<pipeline::FrameFeature>& frames,
                        const std::vector<double>& times, const FeatureConfig& cfg, const AlignOptions& opts) {
  if (tpl.keyframes.empty() || frames.empty() || times.size() != frames.size()) return kInf;
  KeyframeAligner al(&tpl, opts);
  std::vector<double> cost(tpl.keyframes.size());
  double best = kInf;
  for (size_t t = 0; t < frames.size(); ++t) {
    for (size_t i = 0; i < cost.size(); ++i) cost[i] = pipeline::frame_distance(frames[t], tpl.keyframes[i], cfg);
    if (auto a = al.push(times[t], cost)) best = std::min(best, a->distance);
  }
  return best;
}

std::map<std::string, double> class_thresholds(const std::vector<Template>& templates, const FeatureConfig& cfg,
                                               double q, double scale, const AlignOptions& opts) {
  // Another clip's key-frames as the stream, with their times (once per clip).
  std::vector<std::vector<double>> times(templates.size());
  for (size_t k = 0; k < templates.size(); ++k) times[k] = keyframe_times_of(templates[k]);
  std::map<std::string, std::vector<const Template*>> by_class;
  for (const auto& t : templates)
    if (!t.keyframes.empty()) by_class[t.label].push_back(&t);
  std::map<std::string, double> out;
  for (const auto& [label, clips] : by_class) {
    if (clips.size() < 2) continue;
    std::vector<double> within, between;
    for (const Template* a : clips) {
      double w = kInf, b = kInf;
      for (size_t k = 0; k < templates.size(); ++k) {
        const Template& other = templates[k];
        if (&other == a || other.keyframes.empty()) continue;
        const double d = aligned_distance(*a, other.keyframes, times[k], cfg, opts);
        if (other.label == label) w = std::min(w, d);
        else b = std::min(b, d);
      }
      if (std::isfinite(w)) within.push_back(w);
      if (std::isfinite(b)) between.push_back(b);
    }
    if (within.empty()) continue;
    // Between the spread of the class (its clips' nearest same-class distances, the `q`
    // quantile) and the nearest other-class distances (their 1 - q quantile): the geometric
    // mean of the two when they are apart.
    const double w = quantile(within, q);
    const double b = between.empty() ? kInf : quantile(between, 1.0 - q);
    // When they overlap (the class's spread reaches past other classes' nearest clips), the
    // other classes' distance: beyond it a match is as likely another class.
    out[label] = (std::isfinite(b) ? (b > w ? std::sqrt(w * b) : b) : w) * scale;
    spdlog::debug("threshold {}: {} clips, nearest same-class q{:.2f} {:.5f}, other-class q{:.2f} {:.5f} -> {:.5f}",
                  label, clips.size(), q, w, 1.0 - q, b, out[label]);
  }
  return out;
}

// ---------------------------------------------------------------- OnlineRecognizer

namespace {

double overlap(double a0, double a1, double b0, double b1) { return std::max(0.0, std::min(a1, b1) - std::max(a0, b0)); }

/// Whether two matches are the same interaction: the same class and overlapping, or any class
/// and sharing most of the shorter one's time.
bool same_interaction(const std::string& la, double a0, double a1, const std::string& lb, double b0, double b1) {
  const double o = overlap(a0, a1, b0, b1);
  if (la == lb) return o > 0.0;
  return o > 0.5 * std::min(a1 - a0, b1 - b0);
}

}  // namespace

OnlineRecognizer::OnlineRecognizer(std::vector<Template> templates, std::map<std::string, double> thresholds,
                                   const PipelineConfig& cfg, RecognizerOptions opts)
    : templates_(std::move(templates)),
      thresholds_(std::move(thresholds)),
      cfg_(cfg),
      opts_(opts),
      kf_(cfg.keyframes, cfg.feature, opts.keyframe_window) {
  for (const auto& t : templates_) {
    auto it = thresholds_.find(t.label);
    if (it == thresholds_.end() || t.keyframes.empty() || !(it->second > 0.0)) continue;
    tracks_.push_back(Track{KeyframeAligner(&t, opts_.align), it->second, std::nullopt});
    max_span_ = std::max(max_span_, tracks_.back().aligner.max_span());
  }
}

void OnlineRecognizer::finalise(Track& tr) {
  if (!tr.active) return;
  const KeyframeAligner::Alignment a = *tr.active;
  tr.active.reset();
  if (a.end - a.start < opts_.min_duration) return;
  pending_.push_back({&tr, a, a.distance / tr.threshold});
}

InteractionEvent OnlineRecognizer::make_event(const Pending& p, double now) const {
  const Template& t = p.track->aligner.tpl();
  InteractionEvent e;
  e.label = t.label;
  e.object = t.object;
  e.start_time = p.a.start;
  e.end_time = p.a.end;
  e.emitted_at = now;
  e.distance = p.a.distance;
  e.score = p.ratio;
  e.best_clip = t.clip_id;
  // The event's own key-frames (§4.1 over its frames), as `bisector index` would take them.
  std::vector<const pipeline::FrameFeature*> frames;
  for (const auto& f : history_)
    if (f.time >= p.a.start - 1e-9 && f.time <= p.a.end + 1e-9) frames.push_back(&f);
  if (!frames.empty()) {
    const auto kr = select_keyframes(
        static_cast<int>(frames.size()), std::vector<bool>(frames.size(), true),
        [&](int i, int j) { return pipeline::d_multi(*frames[i], *frames[j], cfg_.feature); },
        cfg_.keyframes.threshold);
    for (int i : kr.indices) e.keyframes.push_back(KeyFrame{frames[i]->time, frames[i]->frame_no, *frames[i]});
    e.start_frame = frames.front()->frame_no;
    e.end_frame = frames.back()->frame_no;
  }
  return e;
}

void OnlineRecognizer::emit_ready(double now, bool all, std::vector<InteractionEvent>& out) {
  if (pending_.empty()) return;
  // Best first: a match suppresses the worse ones of the same interaction (non-maximum suppression).
  std::sort(pending_.begin(), pending_.end(), [](const Pending& x, const Pending& y) { return x.ratio < y.ratio; });
  std::vector<Pending> keep;
  for (const Pending& p : pending_) {
    const std::string& label = p.track->aligner.tpl().label;
    bool suppressed = false;
    for (const auto& [l, a0, a1] : emitted_)
      if (same_interaction(label, p.a.start, p.a.end, l, a0, a1)) suppressed = true;
    for (const Pending& k : keep)
      if (k.ratio <= p.ratio &&
          same_interaction(label, p.a.start, p.a.end, k.track->aligner.tpl().label, k.a.start, k.a.end))
        suppressed = true;
    if (suppressed) continue;
    // Wait while a better match of the same interaction may still be forming.
    bool wait = false;
    if (!all)
      for (const Track& tr : tracks_)
        if (tr.active && tr.active->distance / tr.threshold < p.ratio &&
            same_interaction(label, p.a.start, p.a.end, tr.aligner.tpl().label, tr.active->start, tr.active->end))
          wait = true;
    if (wait || (!all && now < p.a.last_time + opts_.settle)) {
      keep.push_back(p);
      continue;
    }
    emitted_.push_back({label, p.a.start, p.a.end});
    if (label != "other" || opts_.emit_other) out.push_back(make_event(p, now));
  }
  pending_ = std::move(keep);
  // Emitted matches only matter while new ones can overlap them.
  std::erase_if(emitted_, [&](const auto& e) { return std::get<2>(e) < now - max_span_ - opts_.settle - 1.0; });
}

std::vector<InteractionEvent> OnlineRecognizer::push(const pipeline::FrameFeature& f) {
  std::vector<InteractionEvent> out;
  now_ = f.time;
  kf_.push(f);
  if (f.valid) {
    history_.push_back(f);
    while (!history_.empty() && history_.front().time < now_ - opts_.history) history_.pop_front();
    std::vector<double> cost;
    for (Track& tr : tracks_) {
      const auto& tk = tr.aligner.tpl().keyframes;
      cost.resize(tk.size());
      for (size_t i = 0; i < tk.size(); ++i) cost[i] = pipeline::frame_distance(f, tk[i], cfg_.feature);
      auto a = tr.aligner.push(now_, cost);
      tr.last_ratio = a ? a->distance / tr.threshold : kInf;
      if (!a || !(tr.last_ratio < 1.0)) continue;
      // A match that starts after the current one ended is the next occurrence.
      if (tr.active && a->start > tr.active->end) finalise(tr);
      if (!tr.active || a->distance < tr.active->distance) tr.active = *a;
    }
  }
  update_provisional();
  // Final once it has settled and no path still in progress that shares its time could end
  // better (the remaining key-frames cost at least 0), or at the latest max_wait later.
  for (Track& tr : tracks_)
    if (tr.active && now_ - tr.active->last_time > opts_.settle &&
        (now_ - tr.active->last_time > opts_.settle + opts_.max_wait ||
         !tr.aligner.could_improve(tr.active->distance, tr.active->last_time)))
      finalise(tr);
  emit_ready(now_, false, out);
  return out;
}

std::vector<InteractionEvent> OnlineRecognizer::finish() {
  std::vector<InteractionEvent> out;
  for (Track& tr : tracks_) finalise(tr);
  emit_ready(now_, true, out);
  return out;
}

void OnlineRecognizer::update_provisional() {
  const auto best = best_candidate();
  ProvisionalLabel now{now_, {}, 0.0, 0};
  if (best && best->score < opts_.provisional_limit) now = {now_, best->label, best->score, best->clip};
  if (now.label == provisional_.label) {
    if (!now.label.empty()) provisional_.score = now.score, provisional_.clip = now.clip;
    return;
  }
  provisional_ = now;
  provisional_changes_.push_back(now);
}

std::vector<ProvisionalLabel> OnlineRecognizer::take_provisional() {
  std::vector<ProvisionalLabel> out;
  out.swap(provisional_changes_);
  return out;
}

std::optional<Candidate> OnlineRecognizer::best_candidate() const {
  std::optional<Candidate> best;
  for (const Track& tr : tracks_)
    if (std::isfinite(tr.last_ratio) && (!best || tr.last_ratio < best->score))
      best = Candidate{tr.aligner.tpl().label, tr.last_ratio, tr.aligner.tpl().clip_id, tr.threshold};
  return best;
}

std::vector<Candidate> OnlineRecognizer::class_candidates() const {
  std::map<std::string, Candidate> best;
  for (const auto& [label, threshold] : thresholds_)
    best[label] = Candidate{label, std::numeric_limits<double>::infinity(), 0, threshold};
  for (const Track& tr : tracks_) {
    auto it = best.find(tr.aligner.tpl().label);
    if (it != best.end() && tr.last_ratio < it->second.score) {
      it->second.score = tr.last_ratio;
      it->second.clip = tr.aligner.tpl().clip_id;
      it->second.threshold = tr.threshold;
    }
  }
  std::vector<Candidate> out;
  out.reserve(best.size());
  for (auto& [label, c] : best) out.push_back(std::move(c));
  return out;
}

}  // namespace bisector::recognizer
