// `bisector index DIR|FILES... -o interactions.db`: every labelled segment of every session
// becomes a clip with key-frames for each feature method; all cores; resumable.
#include <bisector/recognizer/indexer.h>
#include <bisector/recognizer/shard.h>

#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <thread>

#include "cli_common.h"
#include "commands.h"

namespace bisector::apps {
namespace {

struct IndexArgs {
  std::vector<std::string> inputs;
  std::string output;
  std::string methods = "all";
  int threads = 0;
  double rate = -1.0;
  std::string config;
  bool reindex = false;
  std::string shard;
};

void run_index(const IndexArgs& a) {
  recognizer::IndexOptions opts;
  opts.methods = recognizer::parse_method_list(a.methods);
  opts.threads = a.threads;
  opts.rate = a.rate;
  opts.reindex = a.reindex;
  opts.config = config_or_default(a.config);
  std::optional<recognizer::ShardSpec> shard;
  if (!a.shard.empty()) {
    auto s = recognizer::parse_shard(a.shard);
    if (!s) throw BisectorError(s.error());
    shard = *s;
  }
  auto files = session_files(a.inputs, "index");  // a missing file is reported by the indexer
  if (files.empty()) throw BisectorError("no session files to index");
  if (shard) {
    const size_t all = files.size();
    files = recognizer::select_shard(files, *shard);
    std::fprintf(stderr, "part %s: %zu of %zu sessions\n", recognizer::to_string(*shard).c_str(),
                 files.size(), all);
  }
  auto db = recognizer::Database::open(a.output);
  if (!db.ok()) throw BisectorError(db.error());
  if (shard)
    if (auto st = recognizer::record_shard(*db, *shard); !st) throw BisectorError(st.error());
  const bool tty = isatty(fileno(stderr));
  const auto t0 = std::chrono::steady_clock::now();
  auto progress = [&](const recognizer::IndexProgress& p) {
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double eta =
        p.sessions_done ? el / p.sessions_done * (p.sessions_total - p.sessions_done) : 0;
    if (tty) {
      const int width = 30,
                fill = p.sessions_total ? width * p.sessions_done / p.sessions_total : 0;
      std::fprintf(stderr, "\r[%s%s] %d/%d sessions, %d clips, %.0f s left   ",
                   std::string(fill, '#').c_str(), std::string(width - fill, '.').c_str(),
                   p.sessions_done, p.sessions_total, p.clips, eta);
      if (p.status.rfind("failed", 0) == 0)
        std::fprintf(stderr, "\n%s: %s\n", p.path.c_str(), p.status.c_str());
    } else {
      std::fprintf(stderr, "[%d/%d] %s: %s\n", p.sessions_done, p.sessions_total, p.path.c_str(),
                   p.status.c_str());
    }
  };
  const auto rep = recognizer::index_sessions(*db, files, opts, progress);
  if (tty) std::fprintf(stderr, "\n");
  for (const auto& p : rep.problems) std::fprintf(stderr, "warning: %s\n", p.c_str());
  const int cores =
      opts.threads > 0 ? opts.threads : static_cast<int>(std::thread::hardware_concurrency());
  std::printf(
      "%d sessions: %d indexed, %d already indexed, %d failed; %d clips, %llu frames in "
      "%.1f s (%.2f clips/s, %.2f clips/s/core) -> %s\n",
      rep.sessions, rep.indexed, rep.skipped, rep.failed, rep.clips,
      static_cast<unsigned long long>(rep.frames), rep.seconds,
      rep.seconds > 0 ? rep.clips / rep.seconds : 0.0,
      rep.seconds > 0 ? rep.clips / rep.seconds / std::max(1, cores) : 0.0, a.output.c_str());
  if (rep.failed > 0) throw CLI::RuntimeError(2);
}

}  // namespace

void register_index(CLI::App& app) {
  auto a = std::make_shared<IndexArgs>();
  auto* cmd = app.add_subcommand(
      "index",
      "Index recorded sessions into an interaction database: every labelled segment becomes a "
      "clip with the key-frames of each feature method (paper §4.1). Uses every core, shows a "
      "progress bar on a terminal, skips sessions already indexed (same file content), resumes "
      "an interrupted run (one transaction per session) and reports corrupt sessions without "
      "stopping. Exit code 2 if any session failed.");
  cmd->add_option("INPUTS", a->inputs, "Session files (.bsn) or directories searched for them")
      ->required();
  cmd->add_option("-o,--output", a->output, "The database file (created if missing)")->required();
  cmd->add_option("--methods", a->methods,
                  "Comma-separated feature methods to index: multi_pfh, multi, pfh, pos, "
                  "rela_coor, rela_dis, rela_trans, or all")
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "Worker threads for the features (0 = all cores)")
      ->capture_default_str();
  cmd->add_option("--rate", a->rate,
                  "Frames per second given to the features (default: the pipeline config's "
                  "live.feature_rate, as the live recognizer sees them; 0 = every frame)");
  cmd->add_option("--config", a->config,
                  "Pipeline config TOML (default: config/pipeline/default.toml)");
  cmd->add_flag("--reindex", a->reindex, "Recompute sessions that are already in the database");
  cmd->add_option("--shard", a->shard,
                  "I/N: index only part I (0..N-1, like sbatch --array=0-(N-1) and "
                  "SLURM_ARRAY_TASK_ID) of N parts of the sessions, into a database of its own; "
                  "`bisector db merge` joins the N parts. A session's part follows from its "
                  "content hash: it does not change when sessions are added. An empty part is "
                  "still a valid database (docs/cluster.md)");
  cmd->callback([a] { run_index(*a); });
}

}  // namespace bisector::apps
