// The pruned k-NN returns exactly the brute-force k-NN (ties and all) with fewer DTWs;
// single-frame retrieval picks each clip's nearest key-frame.
#include <bisector/recognizer/retrieval.h>

#include <catch2/catch.hpp>

#include <random>

using namespace bisector;
using namespace bisector::recognizer;

namespace {
// Clustered random sequences: `clusters` centres, each clip a noisy walk near one centre.
std::vector<Sequence> clustered(std::mt19937& rng, int count, int dim, int clusters, float spread) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::normal_distribution<float> g(0.0f, spread);
  std::vector<std::vector<float>> centres(clusters, std::vector<float>(dim));
  for (auto& c : centres)
    for (auto& x : c) x = u(rng);
  std::vector<Sequence> out;
  for (int i = 0; i < count; ++i) {
    const auto& c = centres[i % clusters];
    const int frames = 2 + static_cast<int>(u(rng) * 7);
    std::vector<std::vector<float>> f(frames, std::vector<float>(dim));
    for (auto& fr : f)
      for (int k = 0; k < dim; ++k) fr[k] = std::max(0.0f, c[k] + g(rng));
    out.push_back(Sequence::from(f));
  }
  return out;
}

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
