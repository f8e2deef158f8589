// Every clip of one method in one contiguous block of floats, with the per-clip summary the
// k-NN cascade prunes with (the key-frames' axis-aligned bounding box). At a million clips a
// vector per clip costs three allocations each and scatters the frames over the heap; here a
// clip is an offset into one array and its frames are read in place (SequenceView).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace bisector::recognizer {

struct Sequence;

/// A clip's key-frames read in place: `frames` x `dim` floats row-major, and the box [lo, hi]
/// (dim floats each). Valid as long as what it points into.
struct SequenceView {
  int frames = 0;
  int dim = 0;
  const float* data = nullptr;
  const float* lo = nullptr;
  const float* hi = nullptr;
  const float* frame(int i) const { return data + static_cast<size_t>(i) * dim; }
  const float* first() const { return data; }
  const float* last() const { return frame(frames - 1); }
};

/// The axis-aligned box of `count` frames of `dim` floats: lo and hi get dim floats each (0
/// when count is 0).
void frame_box(const float* frames, int count, int dim, float* lo, float* hi);

/// Clips of one state-vector length `dim`, in the order added (a clip's index is its position).
class ClipStore {
 public:
  explicit ClipStore(int dim = 0) : dim_(dim) {}

  /// Reserves room for `clips` clips of `frames` key-frames in all (avoids regrowth at scale).
  void reserve(size_t clips, size_t frames);
  /// Appends a clip of `count` key-frames (count x dim floats, row-major) and its box. A clip
  /// of 0 frames is kept as an empty entry (never a neighbour), so indices stay aligned.
  void add(const float* frames, int count);
  /// Appends `s`; a sequence of another length than dim() is kept as an empty entry.
  void add(const Sequence& s);
  /// The store of `seqs`, all of length `dim` (others become empty entries).
  static ClipStore from(const std::vector<Sequence>& seqs, int dim);
  /// Releases capacity reserved beyond what is held.
  void shrink_to_fit();

  int dim() const { return dim_; }
  size_t size() const { return offsets_.size() - 1; }
  size_t total_frames() const { return offsets_.back(); }
  int frames(size_t i) const { return static_cast<int>(offsets_[i + 1] - offsets_[i]); }
  SequenceView clip(size_t i) const;
  /// Bytes the store holds in memory (the capacity of every array: what stays resident).
  size_t bytes() const;

 private:
  int dim_ = 0;
  std::vector<float> data_;           ///< every clip's frames, clip after clip
  std::vector<float> box_;            ///< per clip: lo (dim floats), then hi (dim floats)
  std::vector<uint64_t> offsets_{0};  ///< clip i holds frames [offsets_[i], offsets_[i+1])
};

}  // namespace bisector::recognizer
