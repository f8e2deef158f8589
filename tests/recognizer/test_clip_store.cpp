// ClipStore holds every clip's frames and box contiguously, indices aligned with the input.
#include <bisector/recognizer/clip_store.h>
#include <bisector/recognizer/retrieval.h>

#include <catch2/catch.hpp>

#include <random>

#include "random_sequences.h"

using namespace bisector::recognizer;

TEST_CASE("a store's views hold the sequences' frames and boxes", "[clip_store]") {
  std::mt19937 rng(3);
  auto seqs = test::clustered(rng, 40, 7, 3, 0.2f, 1);
  seqs[5] = Sequence::from({{1.0f, 2.0f}});  // another length: an empty entry
  seqs[9] = Sequence{};                      // no frames: an empty entry
  const ClipStore store = ClipStore::from(seqs, 7);
  REQUIRE(store.size() == seqs.size());
  CHECK(store.dim() == 7);
  size_t frames = 0;
  for (size_t i = 0; i < seqs.size(); ++i) {
    INFO(i);
    const SequenceView v = store.clip(i);
    if (i == 5 || i == 9) {
      CHECK(v.frames == 0);
      continue;
    }
    frames += seqs[i].frames;
    REQUIRE(v.frames == seqs[i].frames);
    CHECK(v.dim == 7);
    CHECK(std::equal(v.data, v.data + seqs[i].data.size(), seqs[i].data.begin()));
    CHECK(std::equal(v.lo, v.lo + 7, seqs[i].lo.begin()));
    CHECK(std::equal(v.hi, v.hi + 7, seqs[i].hi.begin()));
    CHECK(v.last() == v.frame(v.frames - 1));
  }
  CHECK(store.total_frames() == frames);
  CHECK(store.bytes() >= (frames + 2 * 7 * seqs.size()) * sizeof(float));
}

TEST_CASE("a frame box encloses every frame and touches each bound", "[clip_store]") {
  const std::vector<float> f = {1, -2, 3, 0, 5, 2, -1, 4, 3};  // three frames of three
  std::vector<float> lo(3), hi(3);
  frame_box(f.data(), 3, 3, lo.data(), hi.data());
  CHECK(lo == std::vector<float>{-1, -2, 2});
  CHECK(hi == std::vector<float>{1, 5, 3});
  frame_box(f.data(), 0, 3, lo.data(), hi.data());
  CHECK(lo == std::vector<float>{0, 0, 0});
}
