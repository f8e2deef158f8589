// Incremental key-frames, SPRING subsequence DTW, and grouping matches into events.
#include <bisector/recognizer/online.h>

#include <algorithm>
#include <cmath>

namespace bisector::recognizer {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Advances one SPRING column: d(t,i) = c(t,i) + min(d(t-1,i-1), d(t-1,i), d(t,i-1)), with
/// d(t,0) = 0 (start anywhere) and the start index of the chosen predecessor carried.
void advance(size_t t, const std::vector<double>& cost, std::vector<double>& d,
             std::vector<size_t>& s, bool have_prev) {
  const size_t m = cost.size();
  double prev_diag = 0.0;  // d(t-1, i-1); d(t-1, 0) = 0
  size_t prev_diag_s = t;
  double left = 0.0;  // d(t, i-1); d(t, 0) = 0
  size_t left_s = t;
  for (size_t i = 0; i < m; ++i) {
    const double up = have_prev ? d[i] : kInf;  // d(t-1, i)
    const size_t up_s = have_prev ? s[i] : t;
    double best = prev_diag;
    size_t bs = prev_diag_s;
    if (up < best) best = up, bs = up_s;
    if (left < best) best = left, bs = left_s;
    prev_diag = up;
    prev_diag_s = up_s;
    d[i] = cost[i] + best;
    s[i] = bs;
    left = d[i];
    left_s = bs;
  }
}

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

// ---------------------------------------------------------------- SpringMatcher

SpringMatcher::SpringMatcher(const Template* tpl, double threshold)
    : tpl_(tpl), threshold_(threshold), d_(tpl->keyframes.size(), kInf), s_(tpl->keyframes.size(), 0) {}

std::optional<SpringMatcher::Match> SpringMatcher::step(size_t t, const std::vector<double>& cost) {
  const size_t m = d_.size();
  if (m == 0) return std::nullopt;
  advance(t, cost, d_, s_, have_t_);
  have_t_ = true;
  const double eps = threshold_ * static_cast<double>(m);
  std::optional<Match> out;
  if (dmin_ <= eps) {
    bool final = true;
    for (size_t i = 0; i < m && final; ++i) final = d_[i] >= dmin_ || s_[i] > te_;
    if (final) out = flush();
  }
  if (d_[m - 1] <= eps && d_[m - 1] < dmin_) {
    dmin_ = d_[m - 1];
    ts_ = s_[m - 1];
    te_ = t;
  }
  return out;
}

std::optional<SpringMatcher::Match> SpringMatcher::flush() {
  if (!std::isfinite(dmin_)) return std::nullopt;
  Match r{dmin_ / static_cast<double>(d_.size()), ts_, te_};
  // Paths that share the reported match's key-frames may not report it again.
  for (size_t i = 0; i < d_.size(); ++i)
    if (s_[i] <= te_) d_[i] = kInf;
  dmin_ = kInf;
  return r;
}

double SpringMatcher::current() const {
  return d_.empty() ? kInf : d_.back() / static_cast<double>(d_.size());
}

double subsequence_distance(const std::vector<pipeline::FrameFeature>& stream,
                            const std::vector<pipeline::FrameFeature>& tpl, const FeatureConfig& cfg) {
  const size_t m = tpl.size();
  if (m == 0 || stream.empty()) return kInf;
  std::vector<double> d(m, kInf), cost(m);
  std::vector<size_t> s(m, 0);
  double best = kInf;
  for (size_t t = 0; t < stream.size(); ++t) {
    for (size_t i = 0; i < m; ++i) cost[i] = pipeline::frame_distance(stream[t], tpl[i], cfg);
    advance(t, cost, d, s, t > 0);
    best = std::min(best, d[m - 1]);
  }
  return best / static_cast<double>(m);
}

std::map<std::string, double> class_thresholds(const std::vector<Template>& templates,
                                               const FeatureConfig& cfg, double q, double scale) {
  std::map<std::string, std::vector<const Template*>> by_class;
  for (const auto& t : templates)
    if (!t.keyframes.empty()) by_class[t.label].push_back(&t);
  std::map<std::string, double> out;
  for (const auto& [label, clips] : by_class) {
    if (clips.size() < 2) continue;
    std::vector<double> nn;
    for (const Template* a : clips) {
      double best = kInf;
      for (const Template* b : clips)
        if (a != b) best = std::min(best, subsequence_distance(a->keyframes, b->keyframes, cfg));
      if (std::isfinite(best)) nn.push_back(best);
    }
    if (!nn.empty()) out[label] = quantile(nn, q) * scale;
  }
  return out;
}

// ---------------------------------------------------------------- OnlineRecognizer

OnlineRecognizer::OnlineRecognizer(std::vector<Template> templates,
                                   std::map<std::string, double> thresholds,
                                   const PipelineConfig& cfg, RecognizerOptions opts)
    : templates_(std::move(templates)),
      thresholds_(std::move(thresholds)),
      cfg_(cfg),
      opts_(opts),
      kf_(cfg.keyframes, cfg.feature, opts.keyframe_window) {
  for (const auto& t : templates_) {
    auto it = thresholds_.find(t.label);
    if (it == thresholds_.end() || t.keyframes.empty()) continue;
    matchers_.emplace_back(&t, it->second);
  }
}

void OnlineRecognizer::collect(const SpringMatcher& m, const SpringMatcher::Match& match) {
  if (match.start < history_base_) return;  // its key-frames are no longer held
  const KeyFrame& a = history_[match.start - history_base_];
  const KeyFrame& b = history_[match.end - history_base_];
  if (b.time - a.time < opts_.min_duration) return;
  if (a.time < last_emitted_end_) return;  // part of an interaction already reported
  pending_.push_back({&m, match, a.time, b.time, match.distance / m.threshold()});
}

void OnlineRecognizer::emit_ready(double now, bool all, std::vector<InteractionEvent>& out) {
  if (pending_.empty()) return;
  std::sort(pending_.begin(), pending_.end(),
            [](const Pending& x, const Pending& y) { return x.start_time < y.start_time; });
  std::vector<Pending> keep;
  size_t i = 0;
  while (i < pending_.size()) {
    // One group: candidates whose intervals overlap, transitively.
    size_t j = i + 1;
    double group_end = pending_[i].end_time;
    while (j < pending_.size() && pending_[j].start_time <= group_end) {
      group_end = std::max(group_end, pending_[j].end_time);
      ++j;
    }
    if (all || now > group_end + opts_.settle) {
      const Pending* best = &pending_[i];
      for (size_t k = i; k < j; ++k)
        if (pending_[k].ratio < best->ratio) best = &pending_[k];
      last_emitted_end_ = std::max(last_emitted_end_, best->end_time);
      const bool is_other = best->m->tpl().label == "other";
      if (!is_other || opts_.emit_other) {
        InteractionEvent e;
        e.label = best->m->tpl().label;
        e.object = best->m->tpl().object;
        e.start_time = best->start_time;
        e.end_time = best->end_time;
        e.emitted_at = now;
        e.distance = best->match.distance;
        e.score = best->ratio;
        e.best_clip = best->m->tpl().clip_id;
        for (size_t t = best->match.start; t <= best->match.end; ++t)
          if (t >= history_base_) e.keyframes.push_back(history_[t - history_base_]);
        if (!e.keyframes.empty()) {
          e.start_frame = e.keyframes.front().frame_no;
          e.end_frame = e.keyframes.back().frame_no;
        }
        out.push_back(std::move(e));
      }
    } else {
      keep.insert(keep.end(), pending_.begin() + static_cast<long>(i), pending_.begin() + static_cast<long>(j));
    }
    i = j;
  }
  pending_ = std::move(keep);
}

void OnlineRecognizer::trim_history() {
  constexpr size_t kMaxHistory = 4096;
  if (history_.size() <= kMaxHistory) return;
  const size_t drop = history_.size() - kMaxHistory / 2;
  history_.erase(history_.begin(), history_.begin() + static_cast<long>(drop));
  history_base_ += drop;
}

std::vector<InteractionEvent> OnlineRecognizer::push(const pipeline::FrameFeature& f) {
  std::vector<InteractionEvent> out;
  now_ = f.time;
  if (auto k = kf_.push(f)) {
    history_.push_back(*k);
    std::vector<double> cost;
    for (auto& m : matchers_) {
      const auto& tk = m.tpl().keyframes;
      cost.resize(tk.size());
      for (size_t i = 0; i < tk.size(); ++i) cost[i] = pipeline::frame_distance(k->feature, tk[i], cfg_.feature);
      if (auto r = m.step(t_, cost)) collect(m, *r);
    }
    ++t_;
    last_kf_time_ = now_;
    idle_flushed_ = false;
    trim_history();
  } else if (!idle_flushed_ && now_ - last_kf_time_ > opts_.idle_close) {
    for (auto& m : matchers_)
      if (auto r = m.flush()) collect(m, *r);
    idle_flushed_ = true;
  }
  emit_ready(now_, false, out);
  return out;
}

std::vector<InteractionEvent> OnlineRecognizer::finish() {
  std::vector<InteractionEvent> out;
  for (auto& m : matchers_)
    if (auto r = m.flush()) collect(m, *r);
  emit_ready(now_, true, out);
  return out;
}

std::optional<Candidate> OnlineRecognizer::best_candidate() const {
  std::optional<Candidate> best;
  for (const auto& m : matchers_) {
    const double r = m.current() / m.threshold();
    if (std::isfinite(r) && (!best || r < best->score)) best = Candidate{m.tpl().label, r, m.tpl().clip_id};
  }
  return best;
}

}  // namespace bisector::recognizer
