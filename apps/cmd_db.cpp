// `bisector db info|list-log|promote|reject|copy`: what a database holds, the live pipeline's
// interaction log, turning a logged interaction into a labelled clip or rejecting it, and
// moving a database between SQLite and PostgreSQL. Every --db takes a file or a postgresql://
// URI.
#include <bisector/recognizer/database.h>
#include <bisector/recognizer/indexer.h>

#include <cstdio>
#include <ctime>
#include <filesystem>
#include <optional>

#include "commands.h"

namespace bisector::apps {
namespace {

recognizer::Database open_existing(const std::string& path) {
  if (!recognizer::Database::is_server_target(path) && !std::filesystem::exists(path))
    throw BisectorError(Error{"no such database", path, {}, {}});
  auto db = recognizer::Database::open(path);
  if (!db.ok()) throw BisectorError(db.error());
  return std::move(db.value());
}

void run_info(const std::string& path) {
  auto db = open_existing(path);
  auto info = db.info();
  if (!info.ok()) throw BisectorError(info.error());
  std::printf("%s: %s, schema %d, %d sessions indexed, %d failed, %d logged interactions "
              "(%d promoted, %d rejected)\n",
              db.path().c_str(), db.engine().c_str(), info->schema_version, info->sessions_indexed,
              info->sessions_failed, info->log_entries, info->log_promoted, info->log_rejected);
  for (const auto& [method, by_label] : info->clips) {
    int total = 0;
    for (const auto& [l, n] : by_label) total += n;
    std::printf("  %-11s %5d clips:", method.c_str(), total);
    for (const auto& [l, n] : by_label) std::printf(" %s %d", l.c_str(), n);
    std::printf("\n");
  }
  auto rate = recognizer::indexed_rate(db);
  if (rate.ok() && rate->has_value())
    std::printf("  indexed at %g frames/s (bisector index --rate; queries use the same)\n", **rate);
  if (info->thresholds.empty()) std::printf("  no class thresholds set\n");
  for (const auto& [l, t] : info->thresholds) std::printf("  threshold %-10s %.6g\n", l.c_str(), t);
}

void run_list_log(const std::string& path, int limit, const std::string& state) {
  std::optional<recognizer::LogState> only;
  if (!state.empty() && !(only = recognizer::parse_log_state(state)))
    throw BisectorError("--state is logged, promoted or rejected, not \"" + state + "\"");
  auto db = open_existing(path);
  auto log = db.list_log(limit, only);
  if (!log.ok()) throw BisectorError(log.error());
  std::printf("%6s  %-19s  %-10s  %9s  %9s  %10s  %6s  %-8s  %8s  %s\n", "id", "logged", "class",
              "start s", "end s", "score", "clip", "state", "promoted", "source");
  for (const auto& e : *log) {
    char when[32];
    const std::time_t t = static_cast<std::time_t>(e.created_at);
    std::strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S", std::localtime(&t));
    const std::string why = e.reject_reason.empty() ? "" : "  (rejected: " + e.reject_reason + ")";
    std::printf("%6lld  %-19s  %-10s  %9.3f  %9.3f  %10.5g  %6s  %-8s  %8s  %s%s\n",
                static_cast<long long>(e.id), when, e.label.c_str(), e.start, e.end, e.score,
                e.best_clip ? std::to_string(*e.best_clip).c_str() : "-",
                recognizer::to_string(recognizer::log_state(e)),
                e.promoted_clip ? std::to_string(*e.promoted_clip).c_str() : "-", e.source.c_str(),
                why.c_str());
  }
  if (log->empty() && only) std::printf("(no %s entries in the interaction log)\n", state.c_str());
  if (log->empty() && !only) std::printf("(the interaction log is empty)\n");
}

void run_promote(const std::string& path, int64_t id, const std::string& label) {
  auto db = open_existing(path);
  auto clip = db.promote(id, label);
  if (!clip.ok()) throw BisectorError(clip.error());
  std::printf("logged interaction %lld is now clip %lld (%s)\n", static_cast<long long>(id),
              static_cast<long long>(*clip), label.c_str());
}

void run_reject(const std::string& path, int64_t id, const std::string& reason) {
  auto db = open_existing(path);
  if (auto s = db.reject_logged(id, reason); !s.ok()) throw BisectorError(s.error());
  std::printf("logged interaction %lld rejected%s%s\n", static_cast<long long>(id),
              reason.empty() ? "" : ": ", reason.c_str());
}

void run_copy(const std::string& from, const std::string& to) {
  auto src = open_existing(from);
  auto dst = recognizer::Database::open(to);
  if (!dst.ok()) throw BisectorError(dst.error());
  auto r = dst->copy_from(src);
  if (!r.ok()) throw BisectorError(r.error());
  std::printf("copied %s (%s) to %s (%s): %d sessions, %d clips, %d logged interactions, %d meta "
              "entries\n",
              src.path().c_str(), src.engine().c_str(), dst->path().c_str(), dst->engine().c_str(),
              r->sessions, r->clips, r->log_entries, r->meta);
}

}  // namespace

void register_db_merge(CLI::App& db);  // cmd_db_merge.cpp

void register_db(CLI::App& app) {
  auto path = std::make_shared<std::string>("interactions.db");
  auto* cmd = app.add_subcommand("db", "Inspect an interaction database, curate its log, copy, merge and compare databases");
  cmd->require_subcommand(1);
  auto* info =
      cmd->add_subcommand("info", "Clip counts per method and class, sessions, thresholds");
  info->add_option("--db", *path, "The database: a file, or a postgresql:// URI")->capture_default_str();
  info->callback([path] { run_info(*path); });

  auto limit = std::make_shared<int>(0);
  auto* list =
      cmd->add_subcommand("list-log", "The interactions the live pipeline logged, newest first");
  list->add_option("--db", *path, "The database: a file, or a postgresql:// URI")->capture_default_str();
  list->add_option("--limit", *limit, "Show at most this many (0 = all)")->capture_default_str();
  auto state = std::make_shared<std::string>();
  list->add_option("--state", *state,
                   "Only the entries in this state: logged (neither promoted nor rejected yet), "
                   "promoted or rejected")
      ->check(CLI::IsMember({"logged", "promoted", "rejected"}));
  list->callback([path, limit, state] { run_list_log(*path, *limit, *state); });

  auto id = std::make_shared<int64_t>(0);
  auto label = std::make_shared<std::string>();
  auto* promote = cmd->add_subcommand(
      "promote",
      "Make a logged interaction a labelled clip of the database (so future queries and the "
      "live recognizer match against it)");
  promote->add_option("ID", *id, "The log entry id (see list-log)")->required();
  promote
      ->add_option("--class", *label,
                   "Its class: pick_up, put_down, hold, step_over, or another label")
      ->required();
  promote->add_option("--db", *path, "The database: a file, or a postgresql:// URI")->capture_default_str();
  promote->callback([path, id, label] { run_promote(*path, *id, *label); });

  auto reason = std::make_shared<std::string>();
  auto* reject = cmd->add_subcommand(
      "reject",
      "Mark a logged interaction as not what it was recognised as (a false detection). The\n"
      "entry stays in the log, with the time and the reason; it can no longer be promoted.\n"
      "An unknown id, or an entry already promoted or rejected, is an error.\n"
      "  bisector db reject 42 --reason \"no contact, the hand passed by\"");
  reject->add_option("ID", *id, "The log entry id (see list-log)")->required();
  reject->add_option("--reason", *reason, "Why (shown by list-log)");
  reject->add_option("--db", *path, "The database: a file, or a postgresql:// URI")->capture_default_str();
  reject->callback([path, id, reason] { run_reject(*path, *id, *reason); });

  auto from = std::make_shared<std::string>(), to = std::make_shared<std::string>();
  auto* copy = cmd->add_subcommand(
      "copy",
      "Copy a whole database into a new one, between SQLite and PostgreSQL either way:\n"
      "sessions, clips (ids kept) with every method's key-frames, the interaction log with its\n"
      "promotions, thresholds and meta, in one transaction. DST must be empty.\n"
      "  bisector db copy interactions.db postgresql://lab@dbhost/bisector\n"
      "A server's password comes from ~/.pgpass or PGPASSFILE, never from the command line.");
  copy->add_option("SRC", *from, "The database to copy (file or postgresql:// URI)")->required();
  copy->add_option("DST", *to, "The new database (file or postgresql:// URI)")->required();
  copy->callback([from, to] { run_copy(*from, *to); });
  register_db_merge(*cmd);
}

}  // namespace bisector::apps
