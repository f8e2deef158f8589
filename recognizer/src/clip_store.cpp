// ClipStore: contiguous key-frames and boxes of many clips.
#include <bisector/recognizer/clip_store.h>
#include <bisector/recognizer/retrieval.h>

#include <algorithm>

namespace bisector::recognizer {

void frame_box(const float* frames, int count, int dim, float* lo, float* hi) {
  if (count <= 0) {
    std::fill(lo, lo + dim, 0.0f);
    std::fill(hi, hi + dim, 0.0f);
    return;
  }
  std::copy(frames, frames + dim, lo);
  std::copy(frames, frames + dim, hi);
  for (int i = 1; i < count; ++i) {
    const float* f = frames + static_cast<size_t>(i) * dim;
    for (int k = 0; k < dim; ++k) {
      lo[k] = std::min(lo[k], f[k]);
      hi[k] = std::max(hi[k], f[k]);
    }
  }
}

void ClipStore::reserve(size_t clips, size_t frames) {
  data_.reserve(frames * dim_);
  box_.reserve(clips * 2 * dim_);
  offsets_.reserve(clips + 1);
}

void ClipStore::add(const float* frames, int count) {
  count = std::max(count, 0);
  data_.insert(data_.end(), frames, frames + static_cast<size_t>(count) * dim_);
  const size_t b = box_.size();
  box_.resize(b + 2 * static_cast<size_t>(dim_));
  frame_box(frames, count, dim_, box_.data() + b, box_.data() + b + dim_);
  offsets_.push_back(offsets_.back() + count);
}

void ClipStore::add(const Sequence& s) {
  if (s.dim == dim_)
    add(s.data.data(), s.frames);
  else
    add(nullptr, 0);
}

ClipStore ClipStore::from(const std::vector<Sequence>& seqs, int dim) {
  ClipStore st(dim);
  size_t frames = 0;
  for (const auto& s : seqs) frames += s.dim == dim ? s.frames : 0;
  st.reserve(seqs.size(), frames);
  for (const auto& s : seqs) st.add(s);
  return st;
}

void ClipStore::shrink_to_fit() {
  data_.shrink_to_fit();
  box_.shrink_to_fit();
  offsets_.shrink_to_fit();
}

SequenceView ClipStore::clip(size_t i) const {
  const float* box = box_.data() + i * 2 * dim_;
  return {frames(i), dim_, data_.data() + offsets_[i] * dim_, box, box + dim_};
}

size_t ClipStore::bytes() const {
  return data_.capacity() * sizeof(float) + box_.capacity() * sizeof(float) +
         offsets_.capacity() * sizeof(uint64_t) + sizeof(*this);
}

}  // namespace bisector::recognizer
