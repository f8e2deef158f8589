// The pruned k-NN returns exactly the brute-force k-NN (ties and all) with fewer DTWs;
// single-frame retrieval picks each clip's nearest key-frame.
#include <bisector/recognizer/retrieval.h>

#include <catch2/catch.hpp>

#include <random>

#include "random_sequences.h"

using namespace bisector;
using namespace bisector::recognizer;

namespace {
using test::clustered;

void check_same(const std::vector<Neighbor>& a, const std::vector<Neighbor>& b) {
  REQUIRE(a.size() == b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i].index == b[i].index);
    CHECK(a[i].distance == b[i].distance);
  }
}
}  // namespace

TEST_CASE("pruned k-NN equals brute force for every method", "[retrieval]") {
  std::mt19937 rng(17);
  for (const auto& name : method_names()) {
    INFO(name);
    const auto m = make_method(name, PipelineConfig{});
    const auto db = clustered(rng, 300, m->dim(), 6, 0.05f);
    const auto queries = clustered(rng, 8, m->dim(), 6, 0.05f);
    for (const auto& q : queries)
      for (int k : {1, 5, 20})
        for (double w : {0.0, 0.3}) {
          SearchStats bs, ps;
          const auto brute = knn_brute_force(*m, q, db, k, w, &bs);
          const auto pruned = knn_pruned(*m, q, db, k, w, &ps);
          check_same(brute, pruned);
          CHECK(bs.dtw_started == db.size());
          CHECK(ps.dtw_started <= db.size());
        }
  }
}

TEST_CASE("pruning skips most DTWs on clustered data", "[retrieval]") {
  std::mt19937 rng(23);
  const auto m = make_method("multi_pfh", PipelineConfig{});
  auto db = clustered(rng, 2001, m->dim(), 200, 0.03f);
  const Sequence q = db.back();  // a clip like the others, not in the database
  db.pop_back();
  SearchStats st;
  const auto r = knn_pruned(*m, q, db, 10, 0.0, &st);
  CHECK(r.size() == 10);
  CHECK(st.candidates == 2000);
  INFO(st.dtw_started);
  CHECK(st.dtw_started * 10 < st.candidates);  // >= 10x fewer full DTWs
}

TEST_CASE("ties and duplicates are resolved by candidate order", "[retrieval]") {
  const auto m = make_method("pos", PipelineConfig{});
  std::vector<float> a(m->dim(), 0.0f), b(m->dim(), 0.1f);
  const auto s = Sequence::from({a, b});
  std::vector<Sequence> db = {s, s, s, Sequence::from({b, a}), s};
  const auto brute = knn_brute_force(*m, s, db, 3);
  const auto pruned = knn_pruned(*m, s, db, 3);
  check_same(brute, pruned);
  CHECK(pruned[0].index == 0);
  CHECK(pruned[1].index == 1);
  CHECK(pruned[2].index == 2);
  CHECK(pruned[0].distance == 0.0);
  // Leave-one-out skips the query's own entry.
  const auto loo = knn_pruned(*m, s, db, 1, 0.0, nullptr, 0);
  CHECK(loo[0].index == 1);
}

TEST_CASE("single-frame retrieval ranks clips by their nearest key-frame", "[retrieval]") {
  const auto m = make_method("rela_dis", PipelineConfig{});
  auto vec = [&](float v) { return std::vector<float>(m->dim(), v); };
  std::vector<Sequence> db = {Sequence::from({vec(0.0f), vec(1.0f)}),
                              Sequence::from({vec(0.6f), vec(0.45f), vec(2.0f)}),
                              Sequence::from({vec(3.0f)})};
  const auto q = vec(0.5f);
  const auto r = frame_retrieval(*m, q.data(), db, 0);
  REQUIRE(r.size() == 3);
  CHECK(r[0].index == 1);
  CHECK(r[0].keyframe == 1);
  CHECK(r[0].distance == Approx(0.05 * m->dim()));
  CHECK(r[1].index == 0);
  CHECK(r[1].distance == Approx(0.5 * m->dim()));
  CHECK(r[2].index == 2);
  CHECK(frame_retrieval(*m, q.data(), db, 2).size() == 2);
}

namespace {
// A database with ties: clustered clips (1-frame ones among them), each fifth repeated at once.
std::vector<Sequence> with_duplicates(std::mt19937& rng, int count, int dim) {
  auto base = clustered(rng, count, dim, 5, 0.05f, 1);
  std::vector<Sequence> db;
  for (size_t i = 0; i < base.size(); ++i) {
    db.push_back(base[i]);
    if (i % 5 == 0) db.push_back(base[i]), db.push_back(base[i]);
  }
  return db;
}

void check_accounted(const SearchStats& st, size_t candidates) {
  CHECK(st.candidates == candidates);
  CHECK(st.pruned_index + st.pruned_first_last + st.pruned_box + st.dtw_started == candidates);
}
}  // namespace

TEST_CASE("the store and the coarse index give the brute-force answer, ties and skip included",
          "[retrieval]") {
  std::mt19937 rng(29);
  for (const auto& name : method_names()) {
    const auto m = make_method(name, PipelineConfig{});
    if (!m->distance_is_metric()) continue;
    INFO(name);
    const auto db = with_duplicates(rng, 240, m->dim());
    const ClipStore store = ClipStore::from(db, m->dim());
    ClipIndexOptions io;
    io.top_clusters = 4, io.leaf_size = 15;
    const ClipIndex index(*m, store, io);
    REQUIRE(index.clusters().size() > 8);
    auto queries = clustered(rng, 6, m->dim(), 5, 0.05f, 1);
    queries.push_back(db[0]);   // equal to three entries
    queries.push_back(db[17]);  // equal to one
    for (size_t qi = 0; qi < queries.size(); ++qi)
      for (int k : {1, 2, 5, 20, 400})
        for (double w : {0.0, 0.3})
          for (size_t skip : {static_cast<size_t>(-1), size_t{0}, size_t{1}, size_t{17}}) {
            INFO("query " << qi << " k " << k << " window " << w << " skip " << skip);
            const auto& q = queries[qi];
            const auto brute = knn_brute_force(*m, q, db, k, w, nullptr, skip);
            check_same(brute, knn_brute_force(*m, q, store, k, w, nullptr, skip));
            SearchStats plain, fast;
            check_same(brute, knn_pruned(*m, q, store, k, w, &plain, skip));
            check_same(brute, knn_pruned(*m, q, store, k, w, &fast, skip, &index));
            const size_t candidates = db.size() - (skip < db.size() ? 1 : 0);
            check_accounted(plain, candidates);
            check_accounted(fast, candidates);
            CHECK(plain.pruned_index == 0);
            for (const auto& n : brute) CHECK(n.index != skip);
          }
  }
}

TEST_CASE("the coarse index leaves few DTWs and few frame distances on clustered data",
          "[retrieval]") {
  std::mt19937 rng(31);
  const auto m = make_method("multi_pfh", PipelineConfig{});
  auto db = clustered(rng, 20001, m->dim(), 200, 0.03f);
  const Sequence q = db.back();
  db.pop_back();
  const ClipStore store = ClipStore::from(db, m->dim());
  ClipIndexOptions io;
  io.leaf_size = 20;  // about five centres per natural cluster
  const ClipIndex index(*m, store, io);
  SearchStats plain, fast;
  check_same(knn_pruned(*m, q, store, 10, 0.0, &plain),
             knn_pruned(*m, q, store, 10, 0.0, &fast, -1, &index));
  INFO("index pruned " << fast.pruned_index << ", DTWs " << fast.dtw_started
                       << " (without: " << plain.dtw_started << ")");
  CHECK(fast.pruned_index * 10 > fast.candidates * 9);  // >= 90% of clips need no distance
  CHECK(fast.dtw_started * 100 < fast.candidates);
}

TEST_CASE("knn_pruned refuses an index of another store", "[retrieval]") {
  std::mt19937 rng(37);
  const auto m = make_method("multi_pfh", PipelineConfig{});
  const auto db = clustered(rng, 50, m->dim(), 5, 0.05f);
  const ClipStore store = ClipStore::from(db, m->dim());
  const ClipIndex index(*m, store);
  const ClipStore other = ClipStore::from({db.begin(), db.begin() + 10}, m->dim());
  CHECK_THROWS_AS(knn_pruned(*m, db[0], other, 3, 0.0, nullptr, -1, &index), BisectorError);
}

TEST_CASE("every method's frame distance is symmetric (the bounds rely on it)", "[retrieval]") {
  std::mt19937 rng(53);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (const auto& name : method_names()) {
    const auto m = make_method(name, PipelineConfig{});
    INFO(name);
    for (int t = 0; t < 20; ++t) {
      std::vector<float> a(m->dim()), b(m->dim());
      for (auto& x : a) x = u(rng);
      for (auto& x : b) x = u(rng);
      CHECK(m->distance(a.data(), b.data()) == m->distance(b.data(), a.data()));
    }
  }
}
