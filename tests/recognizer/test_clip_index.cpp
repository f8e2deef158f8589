// The coarse clip index: its bound is a true lower bound of DTW, its clusters partition the
// clips with radii that bound every member's distance to its centre.
#include <bisector/recognizer/clip_index.h>
#include <bisector/recognizer/retrieval.h>

#include <catch2/catch.hpp>

#include <random>
#include <set>

#include "random_sequences.h"

using namespace bisector;
using namespace bisector::recognizer;

TEST_CASE("the index bound never exceeds the DTW distance", "[clip_index]") {
  std::mt19937 rng(41);
  for (const auto& name : method_names()) {
    const auto m = make_method(name, PipelineConfig{});
    if (!m->distance_is_metric()) continue;
    INFO(name);
    // 1-frame sequences among them: a 1 x 1 DTW counts its one cell once, not twice.
    const auto seqs = test::clustered(rng, 60, m->dim(), 3, 0.2f, 1);
    size_t positive = 0;
    for (size_t a = 0; a < seqs.size(); ++a)
      for (size_t b = 0; b < seqs.size(); b += 7) {
        const auto& q = seqs[a];
        const auto& x = seqs[b];
        const auto& c = seqs[(a * 13 + b * 5 + 1) % seqs.size()];  // some centre
        const double dtw_ref = dtw_reference(
            q.frames, x.frames, [&](int i, int j) { return m->distance(q.frame(i), x.frame(j)); });
        const double lb =
            index_lower_bound(first_last_distance(*m, q.view(), c.view()),
                              first_last_distance(*m, c.view(), x.view()), q.frames, x.frames);
        INFO(a << " " << b << " frames " << q.frames << " x " << x.frames);
        CHECK(lb <= dtw_ref);
        positive += lb > 0.0;
      }
    CHECK(positive > 0);  // not trivially 0
  }
}

TEST_CASE("the index bound is the triangle inequality over the largest divisor", "[clip_index]") {
  CHECK(index_lower_bound(5.0, 1.0, 2, 2) == Approx(1.0));
  CHECK(index_lower_bound(5.0, 1.0, 1, 3) == Approx(0.5));  // halved: a 1 x 1 DTW is possible
  CHECK(index_lower_bound(1.0, 1.0, 3, 3) == 0.0);
  CHECK(index_lower_bound(1.0, 2.0, 3, 3) == 0.0);
  CHECK(index_lower_bound(1.0, 0.0, 3, 3) < 1.0 / 6.0);  // the rounding margin
}

TEST_CASE("index clusters partition the clips and bound their members", "[clip_index]") {
  std::mt19937 rng(43);
  const auto m = make_method("multi_pfh", PipelineConfig{});
  auto seqs = test::clustered(rng, 500, m->dim(), 7, 0.05f, 1);
  seqs[3] = Sequence{};  // empty: in no cluster
  const ClipStore store = ClipStore::from(seqs, m->dim());
  ClipIndexOptions io;
  io.top_clusters = 5, io.leaf_size = 30, io.threads = 2;
  const ClipIndex index(*m, store, io);
  CHECK(index.size() == store.size());
  CHECK(index.clusters().size() >= 10);
  std::set<uint32_t> seen;
  for (const auto& c : index.clusters()) {
    REQUIRE(c.end > c.begin);
    for (uint32_t i = c.begin; i < c.end; ++i) {
      const uint32_t x = index.members()[i];
      CHECK(seen.insert(x).second);
      CHECK(index.radii()[i] <= c.radius);
      CHECK(static_cast<double>(index.radii()[i]) >=
            first_last_distance(*m, store.clip(c.centre), store.clip(x)));
      CHECK(static_cast<int>(index.member_frames()[i]) == store.frames(x));
      CHECK(store.frames(x) <= c.max_frames);
    }
  }
  CHECK(seen.size() == store.size() - 1);
  CHECK(seen.count(3) == 0);
  CHECK(index.bytes() > 0);
  // Deterministic for a seed, whatever the threads.
  io.threads = 1;
  const ClipIndex again(*m, store, io);
  CHECK(again.members() == index.members());
}

TEST_CASE("the index refuses a distance that is no metric", "[clip_index]") {
  const auto m = make_method("rela_trans", PipelineConfig{});
  REQUIRE_FALSE(m->distance_is_metric());
  std::mt19937 rng(47);
  const ClipStore store = ClipStore::from(test::clustered(rng, 10, m->dim(), 2, 0.1f), m->dim());
  CHECK_THROWS_AS(ClipIndex(*m, store), BisectorError);
}
