// `bisector db merge PART... -o ALL` joins the parts of a sharded index (`bisector index
// --shard I/N`) into the database one index of all the sessions makes; `bisector db diff A B`
// says whether two databases hold the same (the check of a merge).
#include <bisector/recognizer/merge.h>

#include <chrono>
#include <cstdio>

#include "commands.h"

namespace bisector::apps {
namespace {

struct MergeArgs {
  std::vector<std::string> parts;
  std::string output;
  std::string a, b;
  size_t limit = 20;
};

void run_merge(const MergeArgs& m) {
  const auto t0 = std::chrono::steady_clock::now();
  auto rep = recognizer::merge_databases(m.parts, m.output);
  if (!rep) throw BisectorError(rep.error());
  for (const auto& n : rep->notes) std::fprintf(stderr, "note: %s\n", n.c_str());
  std::printf("%d parts: %d sessions (%d failed), %d clips in %.1f s -> %s\n", rep->parts,
              rep->sessions, rep->failed, rep->clips,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
              m.output.c_str());
}

void run_diff(const MergeArgs& m) {
  auto a = recognizer::Database::open_read_only(m.a);
  if (!a) throw BisectorError(a.error());
  auto b = recognizer::Database::open_read_only(m.b);
  if (!b) throw BisectorError(b.error());
  auto diff = recognizer::database_differences(*a, *b, m.limit);
  if (!diff) throw BisectorError(diff.error());
  if (diff->empty()) {
    std::printf("%s and %s hold the same sessions, clips, key-frames, meta and log\n", m.a.c_str(),
                m.b.c_str());
    return;
  }
  for (const auto& line : *diff) std::printf("%s\n", line.c_str());
  throw CLI::RuntimeError(1);
}

}  // namespace

void register_db_merge(CLI::App& db) {
  auto m = std::make_shared<MergeArgs>();
  auto* merge = db.add_subcommand(
      "merge",
      "Join the parts of a sharded index (`bisector index SRC --shard I/N -o PART.db`, one per "
      "Slurm array task) into the database one `bisector index SRC` makes: the same sessions "
      "(failed "
      "ones too), clips with the same ids in the same (path) order, key-frames of every method and "
      "meta. Class thresholds in a part are not copied (made from that part's clips; computed from "
      "all clips on first use). Refuses, naming the file: a missing or non-database part, parts "
      "that "
      "disagree (index.feature_rate, methods, their versions or parameters), a session in two "
      "parts, "
      "parts of an N-part index that are not all N, and an output that holds clips already.");
  merge->add_option("PARTS", m->parts, "The part databases (all N parts of one --shard N)")
      ->required();
  merge
      ->add_option(
          "-o,--output", m->output,
          "The merged database: a new or empty SQLite file, or a PostgreSQL server as "
          "postgresql://user@host/dbname (the password from ~/.pgpass or PGPASSFILE, never on "
          "the command line)")
      ->required();
  merge->callback([m] { run_merge(*m); });

  auto* diff = db.add_subcommand(
      "diff",
      "Compare two databases: sessions, clips (ids, fields, key-frame indices, times and features "
      "of "
      "every method), meta and logged interactions; only timestamps are ignored. Exit 0 and one "
      "line "
      "if they are the same; else one line per difference and exit 1 (e.g. a merge against a "
      "single-machine index)");
  diff->add_option("A", m->a, "A database")->required();
  diff->add_option("B", m->b, "Another database")->required();
  diff->add_option("--limit", m->limit, "Show at most this many differences (0 = all)")
      ->capture_default_str();
  diff->callback([m] { run_diff(*m); });
}

}  // namespace bisector::apps
