// Recorded sessions: the types, the writer (crash-safe, chunked) and the reader (salvaging).
// The byte layout is documented in docs/session-format.md.
#pragma once

#include <bisector/drivers/source.h>
#include <bisector/result.h>
#include <bisector/rig.h>
#include <bisector/sample.h>

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace bisector::replay {

/// A labelled segment of a session: the ground truth for one interaction.
struct Annotation {
  uint32_t id = 0;     ///< unique within the session, assigned by the writer
  double start = 0.0;  ///< s, host time (recording time)
  double end = 0.0;    ///< s
  std::string label;   ///< class: "pick_up", "put_down", "hold", "step_over", "other:..."
  std::string object;  ///< object name, may be empty
};

/// What the header says about the session.
struct SessionMetadata {
  std::string subject;
  std::string object;
  std::string notes;
  double sample_rate = 0.0;                  ///< Hz, nominal device frame rate
  std::map<std::string, std::string> extra;  ///< free key/value pairs (generator parameters...)
};

/// A whole session in memory.
struct Session {
  uint16_t format_version = 0;
  SessionMetadata metadata;
  RigConfig rig;
  std::vector<SensorSample> samples;         ///< in file order (non-decreasing host_time)
  std::vector<Annotation> annotations;       ///< live ones (removals applied)
  std::vector<drivers::SourceEvent> events;  ///< gaps, resyncs, ... recorded by the source
};

/// Where and why a reader stopped before the end of the file.
struct Damage {
  uint64_t offset = 0;  ///< byte offset of the first bad record
  std::string reason;
};

/// A read session plus, if the file was damaged, what was salvaged before the damage.
struct ReadSession {
  Session session;
  std::optional<Damage> damage;  ///< set when the tail could not be read
  std::string path;
};

/// The newest format version this build writes and reads (docs/session-format.md).
inline constexpr uint16_t kSessionFormatVersion = 1;

/// What the file header holds: everything but the records.
struct SessionHeader {
  uint16_t format_version = 0;
  SessionMetadata metadata;
  RigConfig rig;
  uint64_t records_offset = 0;  ///< byte offset of the first record
};

/// One record of a session file, as the streaming reader returns it.
struct SessionRecord {
  enum class Kind { samples, annotation_add, annotation_remove, event };
  Kind kind = Kind::samples;
  uint64_t offset = 0;                ///< byte offset of the record in the file
  uint32_t size = 0;                  ///< bytes of the whole record (tag, length, CRC, payload)
  std::vector<SensorSample> samples;  ///< Kind::samples
  Annotation annotation;              ///< Kind::annotation_add
  uint32_t removed_id = 0;            ///< Kind::annotation_remove
  drivers::SourceEvent event;         ///< Kind::event
};

/// Reads a session record by record (for files too large to hold in memory). The header is
/// read by open(); next() then returns records until the clean end or the first bad record,
/// after which damage() says where and why. Records of unknown tags with a valid CRC are
/// skipped (forward compatibility within one format version).
class SessionReader {
 public:
  /// Opens `path` and reads its header; hard errors as for read_session().
  static Result<std::unique_ptr<SessionReader>> open(const std::string& path);
  /// Reads from bytes in memory (which must outlive the reader); `name` names it in errors.
  static Result<std::unique_ptr<SessionReader>> from_memory(std::string_view bytes,
                                                            const std::string& name);
  ~SessionReader();
  SessionReader(const SessionReader&) = delete;
  SessionReader& operator=(const SessionReader&) = delete;

  const SessionHeader& header() const;
  /// The next record into `rec`; false at the end of the file or at damage.
  /// With `decode_samples` false, sample chunks are CRC-checked and counted (rec.samples is
  /// left empty, rec.size/offset set) but not decoded: a fast integrity scan.
  bool next(SessionRecord& rec, bool decode_samples = true);
  const std::optional<Damage>& damage() const;
  /// Bytes of the file (or memory buffer).
  uint64_t size() const;
  /// Offset just past the last good record.
  uint64_t offset() const;
  const std::string& path() const;

 private:
  struct Impl;
  friend struct SessionReaderAccess;
  explicit SessionReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Reads a whole session. Hard errors (cannot open, wrong magic, future version, truncated or
/// corrupt header) are Errors naming the file and byte offset; damage after the header is
/// salvaged: everything before the first bad record is returned and `damage` says where.
Result<ReadSession> read_session(const std::string& path);
/// The same from bytes in memory (fuzzing, tests); `name` stands for the path in messages.
Result<ReadSession> read_session_from_memory(std::string_view bytes, const std::string& name);

/// Writer tunables.
struct SessionWriterOptions {
  double flush_interval = 0.1;  ///< s of sample (host) time per chunk
  /// s of wall time between fdatasync() calls (also after the header and at close), made by
  /// a thread of the writer's own so that write() never waits for the disk;
  /// <= 0: never (the OS writes back when it likes; a power cut may lose more than a chunk).
  double sync_interval = 1.0;
  size_t max_chunk_samples = 65536;  ///< a chunk is written when this full, whatever the time
};

/// Writes a session incrementally. Samples are buffered into chunks; a chunk is written
/// (one write(2) of the whole record) when it holds `flush_interval` seconds of data
/// (default 0.1 s) or on flush(), so a crash loses at most the last chunk. Not thread-safe:
/// one thread writes (the writer's own sync thread only ever calls fdatasync).
class SessionWriter {
 public:
  /// Creates (truncates) `path` and writes the header. Throws BisectorError on failure.
  SessionWriter(const std::string& path, const SessionMetadata& meta, const RigConfig& rig,
                double flush_interval = 0.1);
  SessionWriter(const std::string& path, const SessionMetadata& meta, const RigConfig& rig,
                const SessionWriterOptions& opts);
  ~SessionWriter();  ///< closes (flushes) if not closed
  SessionWriter(const SessionWriter&) = delete;
  SessionWriter& operator=(const SessionWriter&) = delete;

  void write(const SensorSample& s);
  void write(const std::vector<SensorSample>& samples);
  void write_event(const drivers::SourceEvent& e);
  /// Appends an annotation record; returns the id it was given.
  uint32_t annotate(const Annotation& a);
  void flush();
  void close();
  uint64_t bytes_written() const;
  /// Samples handed to write() so far, and how many of them are already in the file.
  uint64_t samples_written() const;
  uint64_t samples_flushed() const;
  /// fdatasync() calls made so far (header, periodic, close).
  uint64_t syncs() const;
  const std::string& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Appends an annotation to an existing, undamaged session (never rewrites samples).
Result<uint32_t> append_annotation(const std::string& path, const Annotation& a);
/// Appends a removal record for annotation `id` (an error if no live annotation has it).
Status remove_annotation(const std::string& path, uint32_t id);

/// What `bisector info` reports about a session: counts, timing and data quality.
struct SessionSummary {
  struct Sensor {
    uint16_t id = 0;
    std::string on;  ///< "head", "object box", or "not in rig"
    uint64_t samples = 0;
    std::array<uint64_t, 5> status{};  ///< counts by SensorStatus (ok, missing, ...)
  };
  uint64_t samples = 0;
  uint64_t frames = 0;  ///< distinct device frames (runs of one frame_no)
  uint64_t first_frame = 0, last_frame = 0;
  double first_time = 0.0, last_time = 0.0;  ///< host times of the first and last sample
  double duration = 0.0;                     ///< s, last_time - first_time
  double nominal_rate = 0.0;                 ///< Hz, from the header
  double measured_rate = 0.0;                ///< Hz, (frames - 1) / duration
  uint64_t missing_samples = 0;              ///< rig sensors absent from frames that exist
  uint64_t frame_gaps = 0;                   ///< frames skipped by the frame counter
  uint64_t dropped_frames = 0;               ///< frames the source reported dropped (events)
  std::vector<Sensor> sensors;               ///< by id
  std::map<std::string, uint64_t> events;    ///< count by event kind name
};
SessionSummary summarize(const Session& s);

/// Host time of the session's first sample (0 if it has none): session times given to users
/// ("10 s into the recording") are host_time - session_start(s).
double session_start(const Session& s);

}  // namespace bisector::replay
