// The paper's motion-retrieval evaluation (§5.4): leave-one-out retrieval over all labelled
// clips, per class the averaged precision-recall curve and average precision, and the mean
// over classes (mAP), per method; plus the summary files (the plots of Fig. 13 and Fig. 14
// are viz/plots.h's).
#pragma once

#include <bisector/recognizer/database.h>
#include <bisector/recognizer/retrieval.h>
#include <bisector/result.h>

#include <functional>
#include <string>
#include <vector>

namespace bisector::recognizer {

/// The four evaluated classes; every other label is a distractor ("other").
const std::vector<std::string>& eval_classes();
/// `label` if it is one of eval_classes(), else "other".
std::string eval_class(const std::string& label);

/// Recall levels of the averaged PR curves: 0, 0.05, ..., 1.
inline constexpr int kRecallLevels = 21;

/// One query's ranking: `relevant[k]` says whether the k-th ranked item is relevant;
/// `total_relevant` counts the relevant items in the whole database (minus the query).
struct RankingScore {
  double ap = 0.0;                ///< mean of precision@k over the ranks k of relevant items
  std::vector<double> precision;  ///< interpolated precision at each recall level
};
RankingScore score_ranking(const std::vector<bool>& relevant, int total_relevant);

struct ClassResult {
  std::string label;
  int queries = 0;
  double ap = 0.0;                ///< mean AP over the class's queries
  int top1 = 0;                   ///< queries whose nearest ranked clip is of their class
  std::vector<double> precision;  ///< averaged interpolated PR curve (kRecallLevels)
};

struct MethodResult {
  std::string method;
  int clips = 0;
  double map = 0.0;  ///< mean of the classes' AP (classes with no query left out)
  int queries = 0;
  int top1 = 0;      ///< queries (all classes) whose nearest ranked clip is of their class
  std::vector<ClassResult> classes;
};

using DistanceMatrix = std::vector<std::vector<double>>;

/// Leave-one-out evaluation of a clip x clip distance matrix. Queries: clips of the four
/// classes; ranked: every other clip by (distance, index); relevant: same class. "other"
/// clips are ranked (as distractors) but never queries and never relevant.
MethodResult evaluate_distances(const std::string& method, const DistanceMatrix& d,
                                const std::vector<std::string>& labels);

/// Retrieval of queries against a ranked set: `d[q][j]` the distance of query q to item j.
/// Items j with `excluded(q, j)` are not ranked for q (the query itself, its own subject).
/// Queries: those of the four classes with at least one relevant item left; relevant: same
/// class; "other" items are distractors. Used for leave-one-out (`evaluate_distances`),
/// leave-one-group-out and cross-domain retrieval (queries from one database, items from
/// another).
MethodResult evaluate_retrieval(const std::string& method, const DistanceMatrix& d,
                                const std::vector<std::string>& query_labels,
                                const std::vector<std::string>& item_labels,
                                const std::function<bool(size_t, size_t)>& excluded);
/// Leave-one-group-out over one database: a query never sees a clip of its own group (e.g.
/// its own subject), nor itself.
MethodResult evaluate_distances_grouped(const std::string& method, const DistanceMatrix& d,
                                        const std::vector<std::string>& labels,
                                        const std::vector<std::string>& groups);

/// Each clip's group for leave-one-group-out: "subject" (the subject in its session file's
/// metadata) or "session" (the session file itself). Errors name the session file that cannot
/// be read, or the unknown key.
Result<std::vector<std::string>> clip_groups(const std::vector<ClipRecord>& clips,
                                             const std::string& key);

/// DTW distances of every query to every item under `method` (rows: queries).
DistanceMatrix cross_distance_matrix(const FeatureMethod& method, const std::vector<Sequence>& queries,
                                     const std::vector<Sequence>& items, double window_fraction = 0.0,
                                     int threads = 0);

/// All-pairs DTW distances of `clips` under `method`, on `threads` threads (0 = all cores).
DistanceMatrix distance_matrix(const FeatureMethod& method, const std::vector<Sequence>& clips,
                               double window_fraction = 0.0, int threads = 0);

/// Writes summary.md and summary.json into `dir`.
Status write_eval_summary(const std::string& dir, const std::vector<MethodResult>& results,
                          const std::string& note);

}  // namespace bisector::recognizer
