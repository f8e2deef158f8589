// Splitting a set of session files into N deterministic parts (`bisector index --shard I/N`),
// so that N machines (a Slurm job array) each index one part and `bisector db merge` joins them.
#pragma once

#include <bisector/recognizer/database.h>
#include <bisector/result.h>

#include <string>
#include <vector>

namespace bisector::recognizer {

/// Part `index` of `count`; parts are numbered 0..count-1 (like `sbatch --array=0-(N-1)` and
/// SLURM_ARRAY_TASK_ID).
struct ShardSpec {
  int index = 0;
  int count = 1;
};

/// Parses "I/N" (0 <= I < N, 1 <= N <= 1000000). An Error says what is wrong with `text`.
Result<ShardSpec> parse_shard(const std::string& text);

/// "I/N".
std::string to_string(const ShardSpec& s);

/// The part (0..count-1) of a session with content hash `hash` (file_content_hash: 16 hex
/// digits; any other string is hashed as text). The 64-bit value goes through a bit mixer
/// first (FNV-1a's low bits mix poorly), then modulo `count`. Depends on the content and
/// `count` only: a session keeps its part when others are added, moved or renamed.
int shard_of_hash(const std::string& hash, int count);

/// The files of part `s`, in their given order. A file that cannot be read is put in the
/// part of its path (as text), so that exactly one part reports it as failed.
std::vector<std::string> select_shard(const std::vector<std::string>& files, const ShardSpec& s);

/// The meta key a part records its ShardSpec under ("index.shard" = "I/N"); `db merge` uses it
/// to check that all N parts are there, and does not copy it.
inline constexpr const char* kShardMetaKey = meta_key::kShardSpec;

/// Records `s` in a part's meta; an Error if the database already records another part
/// (indexing two parts into one file would make the completeness check lie).
Status record_shard(Database& db, const ShardSpec& s);

}  // namespace bisector::recognizer
