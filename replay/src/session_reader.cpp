// The session reader: hard errors for an unreadable header, salvage for damaged records.
#include <bisector/replay/session.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "session_codec.h"

namespace bisector::replay {
namespace {

using codec::kMagic;
using codec::kMagicSize;

std::string hex32(uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08x", v);
  return b;
}

bool is_known_tag(uint32_t tag) {
  return tag == codec::kTagSamples || tag == codec::kTagAnnotationAdd ||
         tag == codec::kTagAnnotationRemove || tag == codec::kTagEvent;
}

// Says why 8 bytes that are not the magic look the way they do: a text-mode transfer leaves
// a recognisable trace, anything else is simply not a session.
std::string explain_bad_magic(std::string_view got) {
  if (got.size() >= 4 && got.substr(1, 3) == "BSN") {
    if (uint8_t(got[0]) != 0x89)
      return "wrong magic: the high bit of byte 0 was stripped (7-bit transfer)";
    return "wrong magic: the line endings after \"BSN\" were converted (text-mode transfer)";
  }
  return "not a bisector session file (wrong magic; expected \\x89BSN\\r\\n\\x1a\\n)";
}

}  // namespace

struct SessionReader::Impl {
  std::string path;
  int fd = -1;
  std::string_view mem;
  bool in_memory = false;
  uint64_t size = 0;
  uint64_t pos = 0;
  bool done = false;
  SessionHeader header;
  std::optional<Damage> damage;
  std::string buf;

  ~Impl() {
    if (fd >= 0) ::close(fd);
  }

  // Up to n bytes at `off`: a view into memory, or into `buf` for files; shorter at the end.
  std::string_view fetch(uint64_t off, size_t n) {
    if (in_memory) {
      if (off >= mem.size()) return {};
      return mem.substr(size_t(off), std::min<uint64_t>(n, mem.size() - off));
    }
    buf.resize(n);
    size_t got = 0;
    while (got < n) {
      const ssize_t r = ::pread(fd, buf.data() + got, n - got, off_t(off + got));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) break;  // EOF, or an I/O error that the caller reports as truncation
      got += size_t(r);
    }
    buf.resize(got);
    return buf;
  }

  Error error(std::string msg, uint64_t offset) const {
    return Error{std::move(msg), path, offset, {}};
  }

  std::optional<Error> read_header() {
    const std::string_view pre = fetch(0, codec::kPreambleSize + codec::kHeaderRecordHead);
    const std::string_view magic(kMagic, kMagicSize);
    if (pre.empty()) return error("empty file: no session header", 0);
    if (pre.size() < kMagicSize) {
      if (magic.substr(0, pre.size()) == pre)
        return error("truncated header: the file ends inside the 8-byte magic", pre.size());
      return error(explain_bad_magic(pre), 0);
    }
    if (pre.substr(0, kMagicSize) != magic) return error(explain_bad_magic(pre), 0);
    if (pre.size() < codec::kPreambleSize + codec::kHeaderRecordHead)
      return error("truncated header: the file ends inside the fixed header fields", pre.size());
    codec::Decoder d(pre.substr(kMagicSize));
    uint16_t version = 0, flags = 0;
    uint32_t len = 0, crc = 0;
    d.u16(version) && d.u16(flags) && d.u32(len) && d.u32(crc);
    if (version == 0) return error("invalid format version 0 (corrupt header)", 8);
    if (version > kSessionFormatVersion)
      return error("format version " + std::to_string(version) +
                       " is newer than this build of bisector reads (up to " +
                       std::to_string(kSessionFormatVersion) + "); update bisector",
                   8);
    if (flags != 0) return error("unknown header flags " + std::to_string(flags), 10);
    if (len > codec::kMaxHeaderPayload)
      return error("header length " + std::to_string(len) + " is implausible (corrupt header)", 12);
    const uint64_t payload_at = codec::kPreambleSize + codec::kHeaderRecordHead;
    const std::string_view payload = fetch(payload_at, len);
    if (payload.size() < len)
      return error("truncated header: the header record needs " + std::to_string(len) +
                       " bytes, the file has " + std::to_string(payload.size()),
                   payload_at + payload.size());
    const uint32_t actual = codec::crc32_of(payload);
    if (actual != crc)
      return error("header CRC mismatch (stored " + hex32(crc) + ", computed " + hex32(actual) +
                       "): the header is corrupt",
                   16);
    codec::HeaderFields h;
    std::string why;
    if (!codec::decode_header_payload(payload, h, why))
      return error("corrupt header: " + why, payload_at);
    auto rig = parse_rig(h.rig_toml, path + " (rig in the session header)", h.rig_base_dir);
    if (!rig.ok())
      return error("the rig config in the header is invalid: " + rig.error().to_string(),
                   payload_at);
    header.format_version = version;
    header.metadata = std::move(h.metadata);
    header.rig = std::move(rig.value());
    header.records_offset = payload_at + len;
    pos = header.records_offset;
    return std::nullopt;
  }

  bool set_damage(std::string reason) {
    damage = Damage{pos, std::move(reason)};
    done = true;
    return false;
  }

  // Reads the record at `pos`. Sample chunks decode into `sink` when given (read_session
  // appends straight into the session), else into rec.samples when `decode` is set.
  bool next(SessionRecord& rec, bool decode, std::vector<SensorSample>* sink) {
    while (!done) {
      const std::string_view head = fetch(pos, codec::kRecordHead);
      if (head.empty()) {
        done = true;
        return false;
      }
      if (head.size() < codec::kRecordHead)
        return set_damage("truncated record header: the file ends " + std::to_string(head.size()) +
                          " bytes into a 12-byte record header");
      codec::Decoder d(head);
      uint32_t tag = 0, len = 0, crc = 0;
      d.u32(tag) && d.u32(len) && d.u32(crc);
      const bool known = is_known_tag(tag);
      const std::string what =
          (known ? "" : "unknown ") + std::string("record ") + codec::tag_text(tag);
      if (len > codec::kMaxRecordPayload)
        return set_damage(what + " claims " + std::to_string(len) +
                          " payload bytes, more than the 64 MiB limit (corrupt length)");
      const std::string_view payload = fetch(pos + codec::kRecordHead, len);
      if (payload.size() < len)
        return set_damage("truncated " + what + ": payload of " + std::to_string(len) +
                          " bytes, only " + std::to_string(payload.size()) + " remain");
      const uint32_t actual = codec::record_crc(tag, payload);
      if (actual != crc)
        return set_damage("CRC mismatch in " + what + " (stored " + hex32(crc) + ", computed " +
                          hex32(actual) + ")");
      std::string why;
      bool good = true;
      rec.samples.clear();
      if (tag == codec::kTagSamples) {
        rec.kind = SessionRecord::Kind::samples;
        if (sink != nullptr)
          good = codec::decode_samples(payload, *sink, why);
        else if (decode)
          good = codec::decode_samples(payload, rec.samples, why);
        else
          good = codec::validate_samples(payload, why).has_value();
      } else if (tag == codec::kTagAnnotationAdd) {
        rec.kind = SessionRecord::Kind::annotation_add;
        rec.annotation = {};
        good = codec::decode_annotation(payload, rec.annotation, why);
      } else if (tag == codec::kTagAnnotationRemove) {
        rec.kind = SessionRecord::Kind::annotation_remove;
        good = codec::decode_removal(payload, rec.removed_id, why);
      } else if (tag == codec::kTagEvent) {
        rec.kind = SessionRecord::Kind::event;
        rec.event = {};
        good = codec::decode_event(payload, rec.event, why);
      }
      if (!good) return set_damage("bad " + what + ": " + why);
      const uint64_t at = pos;
      pos += codec::kRecordHead + len;
      if (!known) continue;  // a later minor revision's record: intact, skipped
      rec.offset = at;
      rec.size = uint32_t(codec::kRecordHead + len);
      return true;
    }
    return false;
  }
};

SessionReader::SessionReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SessionReader::~SessionReader() = default;

Result<std::unique_ptr<SessionReader>> SessionReader::open(const std::string& path) {
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (impl->fd < 0) return Error{std::string("cannot open: ") + std::strerror(errno), path, {}, {}};
  struct stat st {};
  if (::fstat(impl->fd, &st) != 0 || !S_ISREG(st.st_mode))
    return Error{"cannot open: not a regular file", path, {}, {}};
  impl->size = uint64_t(st.st_size);
  if (auto e = impl->read_header()) return *e;
  return std::unique_ptr<SessionReader>(new SessionReader(std::move(impl)));
}

Result<std::unique_ptr<SessionReader>> SessionReader::from_memory(std::string_view bytes,
                                                                  const std::string& name) {
  auto impl = std::make_unique<Impl>();
  impl->path = name;
  impl->mem = bytes;
  impl->in_memory = true;
  impl->size = bytes.size();
  if (auto e = impl->read_header()) return *e;
  return std::unique_ptr<SessionReader>(new SessionReader(std::move(impl)));
}

const SessionHeader& SessionReader::header() const { return impl_->header; }
bool SessionReader::next(SessionRecord& rec, bool decode_samples) {
  return impl_->next(rec, decode_samples, nullptr);
}
const std::optional<Damage>& SessionReader::damage() const { return impl_->damage; }
uint64_t SessionReader::size() const { return impl_->size; }
uint64_t SessionReader::offset() const { return impl_->pos; }
const std::string& SessionReader::path() const { return impl_->path; }

// Friend of SessionReader: the whole-file read decodes chunks straight into the session.
struct SessionReaderAccess {
  static Result<ReadSession> read_all(Result<std::unique_ptr<SessionReader>> opened) {
    if (!opened.ok()) return opened.error();
    SessionReader& r = *opened.value();
    SessionReader::Impl& impl = *r.impl_;
    ReadSession out;
    out.path = r.path();
    Session& s = out.session;
    s.format_version = r.header().format_version;
    s.metadata = r.header().metadata;
    s.rig = r.header().rig;
    // Reserve from the file size to avoid regrowth copies of large sessions.
    s.samples.reserve(size_t(std::min<uint64_t>(r.size() / codec::kSampleSize, 1u << 22)));
    SessionRecord rec;
    while (impl.next(rec, true, &s.samples)) {
      switch (rec.kind) {
        case SessionRecord::Kind::samples:
          break;
        case SessionRecord::Kind::annotation_add:
          s.annotations.push_back(rec.annotation);
          break;
        case SessionRecord::Kind::annotation_remove:
          std::erase_if(s.annotations, [&](const Annotation& a) { return a.id == rec.removed_id; });
          break;
        case SessionRecord::Kind::event:
          s.events.push_back(rec.event);
          break;
      }
    }
    out.damage = r.damage();
    return out;
  }
};

Result<ReadSession> read_session(const std::string& path) {
  return SessionReaderAccess::read_all(SessionReader::open(path));
}

Result<ReadSession> read_session_from_memory(std::string_view bytes, const std::string& name) {
  return SessionReaderAccess::read_all(SessionReader::from_memory(bytes, name));
}

double session_start(const Session& s) {
  return s.samples.empty() ? 0.0 : s.samples.front().host_time;
}

}  // namespace bisector::replay
