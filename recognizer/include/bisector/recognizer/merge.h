// Joining the parts of a sharded index (`bisector index --shard I/N`) into one database, and
// comparing two databases. Both go through the Database API only, so either end may be any
// backend Database::open accepts (an SQLite file or a PostgreSQL URI).
#pragma once

#include <bisector/recognizer/database.h>
#include <bisector/result.h>

#include <string>
#include <vector>

namespace bisector::recognizer {

struct MergeReport {
  int parts = 0;
  int sessions = 0, failed = 0;  ///< session records written (failed: of which failed)
  int clips = 0;
  std::vector<std::string> notes;  ///< what was left out, and why (stale thresholds)
};

/// Writes into `output` (opened with Database::open once the parts are checked) exactly the
/// database one `bisector index` of all the parts' sessions, in path order, would have made: the
/// sessions (failed ones too) in path order, each with its clips in their order, so clip ids follow
/// path order; the key-frames of every method; the meta (index.feature_rate, ...). Class thresholds
/// of the parts are not copied: they were made from a part's clips only (the recognizer computes
/// them from all clips on first use).
///
/// Refused, with an Error naming the file: a part that is missing or not an interaction
/// database; parts that disagree on a meta entry (index.feature_rate) or on the methods, their
/// versions and parameters; the same session (content hash) in two parts (overlapping part
/// lists, e.g. parts of two different --shard N: nothing is deduplicated); parts of a sharded
/// index (meta index.shard) that do not make up all N parts exactly once; a part with clips
/// outside any session or with logged interactions (not what `bisector index` makes); an
/// output that already holds sessions or clips. Checks all come before the first write; an
/// interrupted merge leaves whole sessions (one transaction each): empty the output and rerun.
Result<MergeReport> merge_databases(const std::vector<std::string>& parts,
                                    const std::string& output);

/// The differences between two databases, one line each, at most `limit` (0 = all): their
/// sessions, clips (ids, fields, key-frames of every method: indices, times, blobs), meta and
/// logged interactions. Only timestamps (created_at, rejected_at) are ignored. Empty: the same.
Result<std::vector<std::string>> database_differences(Database& a, Database& b, size_t limit = 20);

}  // namespace bisector::recognizer
