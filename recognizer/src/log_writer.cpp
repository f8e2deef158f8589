// LogWriter (log_writer.h): a memory queue, a spill file and one writer thread.
#include <bisector/recognizer/log_writer.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <mutex>
#include <optional>
#include <thread>

namespace bisector::recognizer {

namespace {
constexpr const char* kDrainedKey = meta_key::kSpillDrainedThrough;
constexpr size_t kDrainBatch = 64;

using Clock = std::chrono::steady_clock;

std::chrono::duration<double> seconds(double s) { return std::chrono::duration<double>(s); }

// Entries of a spill file not yet written, oldest first; and the drained mark.
struct SpillBacklog {
  std::vector<LoggedInteraction> entries;
  int64_t drained = 0;
};
Result<SpillBacklog> spill_backlog(Database& spill, size_t limit) {
  SpillBacklog b;
  auto mark = spill.meta(kDrainedKey);
  if (!mark.ok()) return mark.error();
  if (*mark) b.drained = std::strtoll((*mark)->c_str(), nullptr, 10);
  auto log = spill.list_log(0);  // newest first
  if (!log.ok()) return log.error();
  for (auto it = log->rbegin(); it != log->rend() && b.entries.size() < limit; ++it)
    if (it->id > b.drained) b.entries.push_back(std::move(*it));
  return b;
}
}  // namespace

std::string default_spill_path(const std::string& target) {
  namespace fs = std::filesystem;
  if (!Database::is_server_target(target)) return target + "-spill.db";
  fs::path base;
  if (const char* x = std::getenv("XDG_STATE_HOME"); x && *x)
    base = x;
  else if (const char* h = std::getenv("HOME"); h && *h)
    base = fs::path(h) / ".local" / "state";
  else
    base = fs::temp_directory_path();
  uint64_t h = 1469598103934665603ull;  // FNV-1a of the URI (its password never stored)
  for (unsigned char c : target) h = (h ^ c) * 1099511628211ull;
  char name[48];
  std::snprintf(name, sizeof name, "log-spill-%016llx.db", static_cast<unsigned long long>(h));
  return (base / "bisector" / name).string();
}

struct LogWriter::State {
  std::string target;
  LogWriterOptions opts;
  mutable std::mutex mu;
  std::condition_variable cv;
  std::deque<LoggedInteraction> mem;
  bool spilling = false;  ///< new entries go to the spill until it is drained (keeps order)
  std::optional<Database> spill_in;  ///< the submitters' handle on the spill (under mu)
  bool stop = false, abandon = false, exited = false;
  LogWriterStatus st;
  std::vector<int64_t> ids;
  std::thread thread;

  bool pending_locked() const { return !mem.empty() || st.pending_spill > 0; }

  // Under mu. Appends to the spill file; false if even that failed (the entry stays in memory).
  bool spill_locked(const LoggedInteraction& e) {
    if (!spill_in) {
      std::error_code ec;
      std::filesystem::create_directories(std::filesystem::path(st.spill_path).parent_path(), ec);
      auto d = Database::open(st.spill_path);
      if (!d.ok()) {
        spdlog::error("interaction log: cannot spill: {}", d.error().to_string());
        return false;
      }
      spill_in.emplace(std::move(d).value());
    }
    auto id = spill_in->log_interaction(e);
    if (!id.ok()) {
      spdlog::error("interaction log: cannot spill: {}", id.error().to_string());
      return false;
    }
    ++st.pending_spill;
    ++st.spilled;
    return true;
  }

  // Under mu. Moves the memory queue to the spill, oldest first (so that the spill, drained
  // in order, keeps the order of submission); false if the spill failed.
  bool spill_all_locked() {
    while (!mem.empty()) {
      if (!spill_locked(mem.front())) return false;
      mem.pop_front();
    }
    return true;
  }

  void failed(const Error& e) {
    std::lock_guard lk(mu);
    if (st.reachable || st.last_error != e.to_string())
      spdlog::warn("interaction log: {} ({} pending; retrying)", e.to_string(),
                   mem.size() + st.pending_spill);
    st.reachable = false;
    st.last_error = e.to_string();
    ++st.failures;
  }

  void run() {
    std::optional<Database> db, spill_out;
    double backoff = opts.retry_initial_s;
    auto pause = [&] {
      std::unique_lock lk(mu);
      cv.wait_for(lk, seconds(backoff), [&] { return abandon; });
      backoff = std::min(backoff * 2, opts.retry_max_s);
    };
    for (;;) {
      {
        std::unique_lock lk(mu);
        cv.wait(lk, [&] { return abandon || stop || pending_locked(); });
        if (abandon || (stop && !pending_locked())) break;
      }
      if (!db) {
        auto d = Database::open(target);
        if (!d.ok()) {
          failed(d.error());
          pause();
          continue;
        }
        db.emplace(std::move(d).value());
      }
      std::optional<LoggedInteraction> head;
      {
        std::lock_guard lk(mu);
        if (!mem.empty()) head = mem.front();
      }
      if (head) {
        auto id = db->log_interaction(*head);
        if (!id.ok()) {
          failed(id.error());
          pause();
          continue;
        }
        std::lock_guard lk(mu);
        // Unless it was moved to the spill meanwhile (where its drain finds it written).
        if (!mem.empty() && mem.front().key == head->key) {
          mem.pop_front();
          ++st.written;
          ids.push_back(*id);
        }
        st.reachable = true;
        backoff = opts.retry_initial_s;
        cv.notify_all();
        continue;
      }
      // The memory queue is empty: the spill's turn.
      if (!spill_out) {
        auto d = Database::open(st.spill_path);
        if (!d.ok()) {
          failed(d.error());
          pause();
          continue;
        }
        spill_out.emplace(std::move(d).value());
      }
      auto backlog = spill_backlog(*spill_out, kDrainBatch);
      if (!backlog.ok()) {
        failed(backlog.error());
        pause();
        continue;
      }
      bool ok = true;
      for (const auto& e : backlog->entries) {
        auto id = db->log_interaction(e);  // the same key: a second try cannot duplicate
        if (!id.ok()) {
          failed(id.error());
          ok = false;
          break;
        }
        if (auto s = spill_out->set_meta(kDrainedKey, std::to_string(e.id)); !s.ok()) {
          failed(s.error());
          ok = false;
          break;
        }
        std::lock_guard lk(mu);
        ++st.written;
        ids.push_back(*id);
        if (st.pending_spill > 0) --st.pending_spill;
        st.reachable = true;
      }
      {
        std::lock_guard lk(mu);
        if (backlog->entries.empty()) st.pending_spill = 0;  // counted entries are all drained
        if (st.pending_spill == 0 && mem.empty()) spilling = false;
        cv.notify_all();
      }
      if (!ok) pause();
      else backoff = opts.retry_initial_s;
    }
    std::lock_guard lk(mu);
    exited = true;
    cv.notify_all();
  }
};

LogWriter::LogWriter(std::string target, LogWriterOptions opts) : s_(std::make_shared<State>()) {
  s_->target = std::move(target);
  s_->opts = std::move(opts);
  s_->st.spill_path = s_->opts.spill_path.empty() ? default_spill_path(s_->target) : s_->opts.spill_path;
  // A spill an earlier run left: its entries are older than anything submitted now.
  if (std::filesystem::exists(s_->st.spill_path)) {
    auto d = Database::open(s_->st.spill_path);
    if (d.ok()) {
      auto b = spill_backlog(*d, static_cast<size_t>(-1));
      if (b.ok() && !b->entries.empty()) {
        s_->st.pending_spill = b->entries.size();
        s_->spilling = true;
        spdlog::info("interaction log: {} entries left in {} by an earlier run are written first",
                     b->entries.size(), s_->st.spill_path);
      }
    } else {
      spdlog::error("interaction log: spill file unusable: {}", d.error().to_string());
    }
  }
  s_->thread = std::thread([s = s_] { s->run(); });
}

LogWriter::~LogWriter() {
  if (s_->thread.joinable()) close(10.0);
}

void LogWriter::submit(LoggedInteraction e) {
  if (e.key.empty()) e.key = new_interaction_key();
  std::lock_guard lk(s_->mu);
  ++s_->st.submitted;
  if (s_->spilling || s_->mem.size() >= s_->opts.memory_capacity) {
    if (!s_->spilling)
      spdlog::warn("interaction log: {} entries waiting; spilling to {}", s_->mem.size(),
                   s_->st.spill_path);
    s_->spilling = true;
    if (s_->spill_all_locked() && s_->spill_locked(e)) {
      s_->cv.notify_all();
      return;
    }
    // The spill failed too (a full disk?): hold it in memory beyond the bound rather than
    // lose it (written before the spill's entries: the one case where order is not kept).
    s_->spilling = false;
  }
  s_->mem.push_back(std::move(e));
  s_->cv.notify_all();
}

LogWriterStatus LogWriter::status() const {
  std::lock_guard lk(s_->mu);
  LogWriterStatus st = s_->st;
  st.pending_memory = s_->mem.size();
  return st;
}

std::vector<int64_t> LogWriter::written_ids() const {
  std::lock_guard lk(s_->mu);
  return s_->ids;
}

bool LogWriter::flush(double timeout_s) {
  std::unique_lock lk(s_->mu);
  return s_->cv.wait_for(lk, seconds(timeout_s), [&] { return !s_->pending_locked(); });
}

LogWriterStatus LogWriter::close(double timeout_s) {
  if (!s_->thread.joinable()) return status();
  {
    std::lock_guard lk(s_->mu);
    s_->stop = true;
    s_->cv.notify_all();
  }
  flush(timeout_s);
  bool exited = false;
  {
    std::unique_lock lk(s_->mu);
    // What is still in memory goes to the spill for the next writer (an entry the thread is
    // writing right now may land in the database as well: its key makes the later drain skip it).
    s_->spill_all_locked();
    s_->abandon = true;
    s_->cv.notify_all();
    // A thread stuck in a call to an unresponsive server is left to finish on its own.
    exited = s_->cv.wait_for(lk, seconds(2.0), [&] { return s_->exited; });
    if (!s_->mem.empty())
      spdlog::error("interaction log: {} entries could neither be written nor spilled to {}",
                    s_->mem.size(), s_->st.spill_path);
  }
  if (exited)
    s_->thread.join();
  else
    s_->thread.detach();
  auto st = status();
  if (st.pending() > 0)
    spdlog::warn("interaction log: {} entries not written to {} yet; kept in {} for the next run",
                 st.pending(), s_->target, st.spill_path);
  return st;
}

}  // namespace bisector::recognizer
