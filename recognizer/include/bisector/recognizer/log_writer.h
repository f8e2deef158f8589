// Writing the interaction log without holding up the pipeline and without losing an entry.
//
// A LogWriter owns a thread that writes submitted interactions into a database (an SQLite
// file or a PostgreSQL server). submit() never waits for the database. While the database
// fails (a server restarting, a network gone, a lock held), entries wait in a bounded memory
// queue; once that is full, the queue and every new entry go to a local SQLite file
// (bisector's own schema, so `bisector db list-log --db SPILL` reads it) until the spill is
// drained, so order is kept. When the database answers again, the
// queue, then the spill, are written. Every entry carries a unique key from its submission on:
// a write retried after a commit whose answer was lost is recognised, never duplicated.
//
// The spill remembers how far it was drained (meta "spill.drained_through"); a writer started
// on a spill left by an earlier run writes its remaining entries first.
#pragma once

#include <bisector/recognizer/database.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace bisector::recognizer {

struct LogWriterOptions {
  size_t memory_capacity = 256;  ///< entries held in memory before spilling to disk
  /// The spill file; empty: default_spill_path(target).
  std::string spill_path;
  double retry_initial_s = 0.1;  ///< first pause after a failure; doubles up to retry_max_s
  double retry_max_s = 2.0;
};

struct LogWriterStatus {
  uint64_t submitted = 0, written = 0;
  size_t pending_memory = 0;  ///< waiting in memory
  size_t pending_spill = 0;   ///< waiting in the spill file
  uint64_t spilled = 0;       ///< ever spilled
  uint64_t failures = 0;      ///< failed write attempts (each retried)
  bool reachable = true;      ///< the last attempt succeeded
  std::string last_error;
  std::string spill_path;
  size_t pending() const { return pending_memory + pending_spill; }
};

/// Where a writer into `target` spills: beside an SQLite file ("FILE-spill.db"); for a server
/// `${XDG_STATE_HOME:-~/.local/state}/bisector/log-spill-HASH.db`, HASH naming the server and
/// database (so a spill is only ever drained into the database it was meant for).
std::string default_spill_path(const std::string& target);

class LogWriter {
 public:
  /// Starts the writer thread; the database is opened there (an unreachable one is retried).
  LogWriter(std::string target, LogWriterOptions opts = {});
  /// close(10 s) if not closed.
  ~LogWriter();
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  /// Queues one interaction (a key is given to it if it has none). Never blocks on the
  /// database; spilling to the local file when the memory queue is full is the one disk
  /// write it may do.
  void submit(LoggedInteraction e);
  LogWriterStatus status() const;
  /// Ids the database gave the written entries, in the order written.
  std::vector<int64_t> written_ids() const;
  /// Waits until nothing is pending, at most timeout_s; true if nothing is.
  bool flush(double timeout_s);
  /// Flushes (at most timeout_s), then stops the thread. What could not be written stays in
  /// (or is moved to) the spill file, for the next writer on it: the status says how many.
  LogWriterStatus close(double timeout_s);

 private:
  struct State;
  std::shared_ptr<State> s_;
};

}  // namespace bisector::recognizer
