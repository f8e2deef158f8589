// Deterministic parts of a session set, by content hash.
#include <bisector/recognizer/shard.h>

#include <fmt/format.h>

#include <charconv>

namespace bisector::recognizer {
namespace {

uint64_t fnv1a(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

// splitmix64's finaliser: every output bit depends on every input bit.
uint64_t mix(uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ull;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

bool parse_int(const std::string& s, int& out) {
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size();
}

}  // namespace

Result<ShardSpec> parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  ShardSpec s;
  if (slash == std::string::npos || !parse_int(text.substr(0, slash), s.index) ||
      !parse_int(text.substr(slash + 1), s.count))
    return Error{
        fmt::format("--shard '{}' is not I/N (two whole numbers, e.g. 0/4)", text), {}, {}, {}};
  if (s.count < 1 || s.count > 1000000)
    return Error{fmt::format("--shard '{}': N must be 1 to 1000000", text), {}, {}, {}};
  if (s.index < 0 || s.index >= s.count)
    return Error{
        fmt::format("--shard '{}': parts are numbered 0 to {} (like sbatch --array=0-{} and "
                    "SLURM_ARRAY_TASK_ID)",
                    text, s.count - 1, s.count - 1),
        {},
        {},
        {}};
  return s;
}

std::string to_string(const ShardSpec& s) { return fmt::format("{}/{}", s.index, s.count); }

int shard_of_hash(const std::string& hash, int count) {
  if (count <= 1) return 0;
  uint64_t v = 0;
  const auto r = std::from_chars(hash.data(), hash.data() + hash.size(), v, 16);
  if (hash.size() != 16 || r.ec != std::errc{} || r.ptr != hash.data() + hash.size())
    v = fnv1a(hash);
  return static_cast<int>(mix(v) % static_cast<uint64_t>(count));
}

std::vector<std::string> select_shard(const std::vector<std::string>& files, const ShardSpec& s) {
  std::vector<std::string> out;
  for (const auto& f : files) {
    auto h = file_content_hash(f);
    if (shard_of_hash(h.ok() ? *h : "path:" + f, s.count) == s.index) out.push_back(f);
  }
  return out;
}

Status record_shard(Database& db, const ShardSpec& s) {
  auto old = db.meta(kShardMetaKey);
  if (!old.ok()) return old.error();
  if (old->has_value() && **old != to_string(s))
    return Error{fmt::format("the database holds part {} already; part {} needs a file of its own",
                             **old, to_string(s)),
                 db.path(),
                 {},
                 {}};
  return db.set_meta(kShardMetaKey, to_string(s));
}

}  // namespace bisector::recognizer
