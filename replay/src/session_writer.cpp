// The session writer (chunked, one write(2) per record batch, fdatasync about once a second on
// a thread of its own) and the annotation appender.
#include <bisector/replay/session.h>

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "session_codec.h"

namespace bisector::replay {
namespace {

// Writes all of `bytes` at the end of `fd`. One write(2) normally; it loops only on a partial
// write (disk full, signal), which leaves at worst a truncated last record for the reader.
Status write_all(int fd, std::string_view bytes, const std::string& path, uint64_t offset) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t r = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (r < 0) {
      if (errno == EINTR) continue;
      return Error{std::string("write failed: ") + std::strerror(errno), path, offset + done, {}};
    }
    done += size_t(r);
  }
  return {};
}

}  // namespace

struct SessionWriter::Impl {
  std::string path;
  SessionWriterOptions opts;
  int fd = -1;
  std::string out;  // reused encode buffer: one write per flush
  std::vector<SensorSample> pending;
  uint64_t bytes = 0;
  uint64_t samples_in = 0;
  uint64_t samples_out = 0;
  uint32_t next_id = 1;
  std::optional<Error> failed;  // the first write error

  // fdatasync runs on its own thread (sync_interval > 0): the writing thread hands each chunk
  // to the kernel with one write(2), which is all a process crash (SIGKILL) needs, and never
  // waits for the disk; the syncer makes what was written durable against a power cut about
  // once per sync_interval, and once at once for the header. close() syncs the rest itself.
  std::thread syncer;
  std::mutex sync_mu;
  std::condition_variable sync_cv;
  bool sync_stop = false;          // guarded by sync_mu
  bool sync_asked = false;         // guarded by sync_mu
  std::atomic<bool> dirty{false};  // written since the last fdatasync began
  std::atomic<uint64_t> syncs{0};

  ~Impl() { stop_syncer(); }

  void emit() {
    if (out.empty()) return;
    if (fd < 0) throw BisectorError(Error{"session writer is closed", path, bytes, {}});
    if (failed) throw BisectorError(*failed);
    const Status st = write_all(fd, out, path, bytes);
    if (!st.ok()) {
      // Disk full, I/O error: the file ends at most in a truncated record (readers stop
      // there, salvage copies what is before it). Nothing more is written; close() only
      // closes the file.
      failed = st.error();
      out.clear();
      throw BisectorError(*failed);
    }
    bytes += out.size();
    out.clear();
    dirty.store(true, std::memory_order_release);
  }
  // Makes everything written so far durable (if anything was written since the last sync).
  // Clearing `dirty` before the call is what keeps it exact: a write that completes after the
  // exchange sets it again and is covered by the next sync.
  void sync_now(int sync_fd) {
    if (!dirty.exchange(false, std::memory_order_acq_rel)) return;
    if (::fdatasync(sync_fd) != 0)
      spdlog::warn("{}: fdatasync failed: {}", path, std::strerror(errno));
    syncs.fetch_add(1, std::memory_order_relaxed);
  }
  void start_syncer() {
    const auto interval = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(opts.sync_interval));
    syncer = std::thread([this, interval, sync_fd = fd] {
      std::unique_lock lock(sync_mu);
      auto next = std::chrono::steady_clock::now() + interval;
      while (true) {
        sync_cv.wait_until(lock, next, [&] { return sync_stop || sync_asked; });
        if (sync_stop) return;
        if (!sync_asked && std::chrono::steady_clock::now() < next) continue;
        sync_asked = false;
        lock.unlock();
        sync_now(sync_fd);
        lock.lock();
        next = std::chrono::steady_clock::now() + interval;
      }
    });
  }
  void ask_sync() {
    {
      std::lock_guard lock(sync_mu);
      sync_asked = true;
    }
    sync_cv.notify_one();
  }
  void stop_syncer() {
    if (!syncer.joinable()) return;
    {
      std::lock_guard lock(sync_mu);
      sync_stop = true;
    }
    sync_cv.notify_one();
    syncer.join();
  }
  // Encodes the pending samples as one chunk record into `out` (not yet written).
  void stage_chunk() {
    if (pending.empty()) return;
    codec::append_samples_record(out, pending);
    samples_out += pending.size();
    pending.clear();
  }
};

SessionWriter::SessionWriter(const std::string& path, const SessionMetadata& meta,
                             const RigConfig& rig, double flush_interval)
    : SessionWriter(path, meta, rig, SessionWriterOptions{flush_interval, 1.0, 65536}) {}

SessionWriter::SessionWriter(const std::string& path, const SessionMetadata& meta,
                             const RigConfig& rig, const SessionWriterOptions& opts)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->opts = opts;
  impl_->opts.max_chunk_samples = std::clamp<size_t>(opts.max_chunk_samples, 1, 65536);
  impl_->fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (impl_->fd < 0)
    throw BisectorError(
        Error{std::string("cannot create session file: ") + std::strerror(errno), path, {}, {}});
  impl_->out = codec::encode_file_header(meta, rig);
  impl_->emit();
  // The header is what makes the file readable at all: the syncer's first job.
  if (opts.sync_interval > 0.0) {
    impl_->start_syncer();
    impl_->ask_sync();
  }
  impl_->pending.reserve(4096);
}

SessionWriter::~SessionWriter() {
  try {
    close();
  } catch (const std::exception& e) {
    spdlog::error("closing session: {}", e.what());
  }
}

void SessionWriter::write(const SensorSample& s) {
  Impl& m = *impl_;
  // Cut before the sample that would make the chunk span flush_interval: chunks then start
  // on a device-frame boundary (samples of one frame share host_time) and hold 0.1 s. The
  // nanosecond slack keeps 24 frames at 240 Hz one chunk despite rounding of the times.
  if (!m.pending.empty() &&
      (std::abs(s.host_time - m.pending.front().host_time) >= m.opts.flush_interval - 1e-9 ||
       m.pending.size() >= m.opts.max_chunk_samples)) {
    m.stage_chunk();
    m.emit();
  }
  m.pending.push_back(s);
  ++m.samples_in;
}

void SessionWriter::write(const std::vector<SensorSample>& samples) {
  for (const SensorSample& s : samples) write(s);
}

void SessionWriter::write_event(const drivers::SourceEvent& e) {
  // The pending samples go first so that file order stays arrival order; one write for both.
  impl_->stage_chunk();
  codec::append_event_record(impl_->out, e);
  impl_->emit();
}

uint32_t SessionWriter::annotate(const Annotation& a) {
  Annotation copy = a;
  copy.id = impl_->next_id++;
  impl_->stage_chunk();
  codec::append_annotation_record(impl_->out, copy);
  impl_->emit();
  return copy.id;
}

void SessionWriter::flush() {
  impl_->stage_chunk();
  impl_->emit();
}

void SessionWriter::close() {
  Impl& m = *impl_;
  if (m.fd < 0) return;
  if (!m.failed) {
    m.stage_chunk();
    m.emit();
  }
  m.stop_syncer();
  if (m.opts.sync_interval > 0.0) m.sync_now(m.fd);
  const int fd = m.fd;
  m.fd = -1;
  if (::close(fd) != 0)
    throw BisectorError(
        Error{std::string("close failed: ") + std::strerror(errno), m.path, m.bytes, {}});
}

uint64_t SessionWriter::bytes_written() const { return impl_->bytes; }
uint64_t SessionWriter::samples_written() const { return impl_->samples_in; }
uint64_t SessionWriter::samples_flushed() const { return impl_->samples_out; }
uint64_t SessionWriter::syncs() const { return impl_->syncs.load(); }
const std::string& SessionWriter::path() const { return impl_->path; }

namespace {

// What appending needs to know about a file: it must be intact to its end.
struct AppendState {
  uint32_t max_id = 0;
  std::set<uint32_t> live;
  uint64_t end = 0;
};

Result<AppendState> scan_for_append(const std::string& path) {
  auto opened = SessionReader::open(path);
  if (!opened.ok()) return opened.error();
  SessionReader& r = *opened.value();
  AppendState st;
  SessionRecord rec;
  while (r.next(rec, /*decode_samples=*/false)) {
    if (rec.kind == SessionRecord::Kind::annotation_add) {
      st.max_id = std::max(st.max_id, rec.annotation.id);
      st.live.insert(rec.annotation.id);
    } else if (rec.kind == SessionRecord::Kind::annotation_remove) {
      st.live.erase(rec.removed_id);
    }
  }
  if (r.damage())
    return Error{"refusing to modify a damaged session (" + r.damage()->reason +
                     "); salvage it first, e.g. `bisector record --source replay:FILE?factor=0 "
                     "-o NEW` copies the readable part",
                 path,
                 r.damage()->offset,
                 {}};
  st.end = r.offset();
  return st;
}

Status append_record_bytes(const std::string& path, const std::string& bytes, uint64_t end) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd < 0)
    return Error{std::string("cannot open for appending: ") + std::strerror(errno), path, {}, {}};
  struct stat st {};
  if (::fstat(fd, &st) != 0 || uint64_t(st.st_size) != end) {
    ::close(fd);
    return Error{
        "the session changed while it was being annotated (is it still recording?)", path, end, {}};
  }
  Status w = write_all(fd, bytes, path, end);
  if (w.ok() && ::fdatasync(fd) != 0)
    w = Error{std::string("fdatasync failed: ") + std::strerror(errno), path, end, {}};
  if (::close(fd) != 0 && w.ok())
    w = Error{std::string("close failed: ") + std::strerror(errno), path, end, {}};
  return w;
}

}  // namespace

Result<uint32_t> append_annotation(const std::string& path, const Annotation& a) {
  if (!std::isfinite(a.start) || !std::isfinite(a.end) || a.end < a.start)
    return Error{"annotation needs finite times with start <= end (got " + std::to_string(a.start) +
                     ".." + std::to_string(a.end) + ")",
                 path,
                 {},
                 {}};
  if (a.label.empty()) return Error{"annotation needs a class label", path, {}, {}};
  auto st = scan_for_append(path);
  if (!st.ok()) return st.error();
  Annotation copy = a;
  copy.id = st->max_id + 1;  // ids are never reused, even after a removal
  std::string bytes;
  codec::append_annotation_record(bytes, copy);
  const Status w = append_record_bytes(path, bytes, st->end);
  if (!w.ok()) return w.error();
  return copy.id;
}

Status remove_annotation(const std::string& path, uint32_t id) {
  auto st = scan_for_append(path);
  if (!st.ok()) return st.error();
  if (!st->live.count(id)) {
    std::string ids;
    for (uint32_t i : st->live) ids += (ids.empty() ? "" : ", ") + std::to_string(i);
    return Error{"no annotation " + std::to_string(id) +
                     " in the session (live ids: " + (ids.empty() ? "none" : ids) + ")",
                 path,
                 {},
                 {}};
  }
  std::string bytes;
  codec::append_removal_record(bytes, id);
  return append_record_bytes(path, bytes, st->end);
}

}  // namespace bisector::replay
