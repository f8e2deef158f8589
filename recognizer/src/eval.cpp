// Leave-one-out retrieval scoring and the summary files.
#include <bisector/recognizer/eval.h>
#include <bisector/replay/session.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <numeric>
#include <sstream>
#include <thread>

namespace bisector::recognizer {

const std::vector<std::string>& eval_classes() {
  static const std::vector<std::string> c = {"pick_up", "put_down", "hold", "step_over"};
  return c;
}

std::string eval_class(const std::string& label) {
  for (const auto& c : eval_classes())
    if (label == c) return c;
  return "other";
}

RankingScore score_ranking(const std::vector<bool>& relevant, int total_relevant) {
  RankingScore s;
  s.precision.assign(kRecallLevels, 0.0);
  if (total_relevant <= 0) return s;
  std::vector<double> prec, rec;
  int hits = 0;
  for (size_t k = 0; k < relevant.size(); ++k) {
    if (!relevant[k]) continue;
    ++hits;
    const double p = static_cast<double>(hits) / static_cast<double>(k + 1);
    s.ap += p;
    prec.push_back(p);
    rec.push_back(static_cast<double>(hits) / total_relevant);
  }
  s.ap /= total_relevant;
  // Interpolated precision: the best precision at any recall >= r (only ranks that hit a
  // relevant item can be maxima, so those suffice).
  for (int l = 0; l < kRecallLevels; ++l) {
    const double r = static_cast<double>(l) / (kRecallLevels - 1);
    double best = 0.0;
    for (size_t i = 0; i < prec.size(); ++i)
      if (rec[i] >= r - 1e-12) best = std::max(best, prec[i]);
    s.precision[l] = best;
  }
  return s;
}

MethodResult evaluate_retrieval(const std::string& method, const DistanceMatrix& d,
                                const std::vector<std::string>& query_labels,
                                const std::vector<std::string>& item_labels,
                                const std::function<bool(size_t, size_t)>& excluded) {
  MethodResult out;
  out.method = method;
  out.clips = static_cast<int>(item_labels.size());
  const size_t nq = query_labels.size(), n = item_labels.size();
  std::vector<std::string> cls(n), qcls(nq);
  for (size_t i = 0; i < n; ++i) cls[i] = eval_class(item_labels[i]);
  for (size_t i = 0; i < nq; ++i) qcls[i] = eval_class(query_labels[i]);
  int classes_used = 0;
  for (const auto& c : eval_classes()) {
    ClassResult cr;
    cr.label = c;
    cr.precision.assign(kRecallLevels, 0.0);
    for (size_t q = 0; q < nq; ++q) {
      if (qcls[q] != c) continue;
      std::vector<size_t> order;
      int members = 0;
      for (size_t j = 0; j < n; ++j)
        if (!excluded(q, j)) {
          order.push_back(j);
          members += cls[j] == c;
        }
      if (members == 0) continue;
      std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
        return d[q][a] < d[q][b] || (d[q][a] == d[q][b] && a < b);
      });
      std::vector<bool> rel(order.size());
      for (size_t k = 0; k < order.size(); ++k) rel[k] = cls[order[k]] == c;
      const auto s = score_ranking(rel, members);
      cr.ap += s.ap;
      cr.top1 += rel[0];
      for (int l = 0; l < kRecallLevels; ++l) cr.precision[l] += s.precision[l];
      ++cr.queries;
    }
    if (cr.queries > 0) {
      cr.ap /= cr.queries;
      for (auto& p : cr.precision) p /= cr.queries;
      out.map += cr.ap;
      ++classes_used;
    }
    out.queries += cr.queries;
    out.top1 += cr.top1;
    out.classes.push_back(cr);
  }
  if (classes_used > 0) out.map /= classes_used;
  return out;
}

MethodResult evaluate_distances(const std::string& method, const DistanceMatrix& d,
                                const std::vector<std::string>& labels) {
  return evaluate_retrieval(method, d, labels, labels, [](size_t q, size_t j) { return q == j; });
}

MethodResult evaluate_distances_grouped(const std::string& method, const DistanceMatrix& d,
                                        const std::vector<std::string>& labels,
                                        const std::vector<std::string>& groups) {
  return evaluate_retrieval(method, d, labels, labels,
                            [&](size_t q, size_t j) { return q == j || groups[q] == groups[j]; });
}

Result<std::vector<std::string>> clip_groups(const std::vector<ClipRecord>& clips,
                                             const std::string& key) {
  if (key != "subject" && key != "session")
    return Error{"unknown group '" + key + "' (subject or session)", {}, {}, {}};
  std::vector<std::string> out;
  std::map<std::string, std::string> subject_of;
  for (const ClipRecord& c : clips) {
    if (key == "session") {
      out.push_back(c.session_path);
      continue;
    }
    auto it = subject_of.find(c.session_path);
    if (it == subject_of.end()) {
      auto r = replay::SessionReader::open(c.session_path);
      if (!r) return r.error();
      it = subject_of.emplace(c.session_path, (*r)->header().metadata.subject).first;
    }
    out.push_back(it->second);
  }
  return out;
}

DistanceMatrix cross_distance_matrix(const FeatureMethod& method, const std::vector<Sequence>& queries,
                                     const std::vector<Sequence>& items, double window_fraction,
                                     int threads) {
  const size_t n = queries.size();
  DistanceMatrix d(n, std::vector<double>(items.size(), 0.0));
  if (threads <= 0) threads = std::max(1u, std::thread::hardware_concurrency());
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i; (i = next++) < n;)
      for (size_t j = 0; j < items.size(); ++j)
        d[i][j] = sequence_distance(method, queries[i], items[j], window_fraction);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  return d;
}

DistanceMatrix distance_matrix(const FeatureMethod& method, const std::vector<Sequence>& clips,
                               double window_fraction, int threads) {
  const size_t n = clips.size();
  DistanceMatrix d(n, std::vector<double>(n, 0.0));
  if (threads <= 0) threads = std::max(1u, std::thread::hardware_concurrency());
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i; (i = next++) < n;)
      for (size_t j = i + 1; j < n; ++j)
        d[i][j] = sequence_distance(method, clips[i], clips[j], window_fraction);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < i; ++j) d[i][j] = d[j][i];
  return d;
}

Status write_eval_summary(const std::string& dir, const std::vector<MethodResult>& results,
                          const std::string& note) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  const std::string md_path = dir + "/summary.md", json_path = dir + "/summary.json";
  std::ofstream md(md_path), js(json_path);
  if (!md) return Error{"cannot write", md_path, {}, {}};
  if (!js) return Error{"cannot write", json_path, {}, {}};
  md << "# Motion retrieval: average precision\n\n";
  if (!note.empty()) md << note << "\n\n";
  md << "| method | clips | mAP | top-1 |";
  for (const auto& c : eval_classes()) md << " AP " << c << " |";
  md << "\n|---|---|---|---|";
  for (size_t i = 0; i < eval_classes().size(); ++i) md << "---|";
  md << "\n" << std::fixed << std::setprecision(3);
  for (const auto& r : results) {
    md << "| " << r.method << " | " << r.clips << " | " << r.map << " | " << r.top1 << "/"
       << r.queries << " |";
    for (const auto& c : r.classes) {
      if (c.queries)
        md << " " << c.ap << " (" << c.queries << ") |";
      else
        md << " - |";
    }
    md << "\n";
  }
  md << "\nIn parentheses: number of queries (clips of that class). Classes with fewer than two "
        "clips have no query and are left out of the mean. top-1: queries whose nearest ranked clip "
        "is of their class.\n";
  js << std::setprecision(6) << "{\n  \"recall_levels\": " << kRecallLevels
     << ",\n  \"methods\": [\n";
  for (size_t m = 0; m < results.size(); ++m) {
    const auto& r = results[m];
    js << "    {\"method\": \"" << r.method << "\", \"clips\": " << r.clips
       << ", \"map\": " << r.map << ", \"queries\": " << r.queries << ", \"top1\": " << r.top1
       << ", \"classes\": [\n";
    for (size_t c = 0; c < r.classes.size(); ++c) {
      const auto& cr = r.classes[c];
      js << "      {\"class\": \"" << cr.label << "\", \"queries\": " << cr.queries
         << ", \"ap\": " << cr.ap << ", \"top1\": " << cr.top1 << ", \"precision\": [";
      for (int l = 0; l < kRecallLevels; ++l) js << (l ? ", " : "") << cr.precision[l];
      js << "]}" << (c + 1 < r.classes.size() ? "," : "") << "\n";
    }
    js << "    ]}" << (m + 1 < results.size() ? "," : "") << "\n";
  }
  js << "  ]\n}\n";
  if (!md || !js) return Error{"write failed", dir, {}, {}};
  return {};
}

}  // namespace bisector::recognizer
