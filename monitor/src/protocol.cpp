// Encoding and validation of the monitor's messages (protocol.h, docs/monitor.md).
#include <bisector/monitor/protocol.h>

#include <nlohmann/json.hpp>

#include <bit>
#include <cmath>
#include <cstring>
#include <regex>

namespace bisector::monitor {
namespace {

static_assert(std::endian::native == std::endian::little, "the wire format is little-endian");

class Writer {
 public:
  explicit Writer(BinaryKind kind, size_t reserve) {
    s_.reserve(reserve);
    s_.append(kMagic.data(), kMagic.size());
    put<uint16_t>(kSchemaVersion);
    put<uint16_t>(static_cast<uint16_t>(kind));
  }
  template <typename T>
  void put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    s_.append(b, sizeof(T));
  }
  template <typename T, size_t N>
  void put(const std::array<T, N>& a) {
    for (const T& v : a) put(v);
  }
  std::string take() { return std::move(s_); }

 private:
  std::string s_;
};

struct DecodeError {
  Error e;
};

class Reader {
 public:
  explicit Reader(std::string_view b) : b_(b) {}
  size_t offset() const { return pos_; }
  size_t left() const { return b_.size() - pos_; }
  [[noreturn]] void fail(const std::string& msg) const { fail_at(pos_, msg); }
  [[noreturn]] static void fail_at(size_t at, const std::string& msg) {
    throw DecodeError{Error{msg, "monitor binary message", at, {}}};
  }
  template <typename T>
  T get() {
    if (left() < sizeof(T)) fail("truncated: " + std::to_string(sizeof(T)) + " bytes wanted, " + std::to_string(left()) + " left");
    T v;
    std::memcpy(&v, b_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  float finite() {
    const float v = get<float>();
    if (!std::isfinite(v)) {
      pos_ -= sizeof(float);
      fail("not a finite number");
    }
    return v;
  }
  std::array<float, 3> vec3() { return {finite(), finite(), finite()}; }
  /// A count of items of `item` bytes each that must fit in what is left.
  uint32_t count(size_t item) {
    const uint32_t n = get<uint32_t>();
    if (static_cast<uint64_t>(n) * item > left()) {
      pos_ -= sizeof(uint32_t);
      fail("count " + std::to_string(n) + " does not fit in the " + std::to_string(left()) + " bytes left");
    }
    return n;
  }
  void expect_end() const {
    if (left() != 0) fail(std::to_string(left()) + " bytes after the end of the message");
  }

 private:
  std::string_view b_;
  size_t pos_ = 0;
};

constexpr int kLevels = 5;
// Regions per body level (body_model.h): 2, 6, 14, 28, 38.
constexpr std::array<int, kLevels> kRegions = {2, 6, 14, 28, 38};

void put_faces(Writer& w, const std::vector<std::array<uint32_t, 3>>& faces, size_t nv) {
  for (const auto& f : faces) {
    for (uint32_t i : f)
      if (i >= nv) throw BisectorError("monitor: a face indexes vertex " + std::to_string(i) + " of " + std::to_string(nv));
    w.put(f);
  }
}

std::vector<std::array<uint32_t, 3>> get_faces(Reader& r, uint32_t nf, uint32_t nv) {
  std::vector<std::array<uint32_t, 3>> faces(nf);
  for (auto& f : faces)
    for (uint32_t& i : f) {
      const size_t at = r.offset();
      i = r.get<uint32_t>();
      if (i >= nv) Reader::fail_at(at, "vertex index " + std::to_string(i) + " out of range (" + std::to_string(nv) + " vertices)");
    }
  return faces;
}

void check_size(size_t bytes) {
  if (bytes > kMaxBinaryBytes)
    throw BisectorError("monitor: a binary message of " + std::to_string(bytes) + " bytes exceeds the limit of " + std::to_string(kMaxBinaryBytes));
}

}  // namespace

std::string_view part_status_name(PartStatus s) {
  switch (s) {
    case PartStatus::ok: return "ok";
    case PartStatus::missing: return "missing";
    case PartStatus::distorted: return "distorted";
    case PartStatus::held: return "held";
    case PartStatus::out_of_range: return "out_of_range";
    case PartStatus::invalid: return "invalid";
  }
  return "unknown";
}

size_t ibs_frame_bytes(size_t v, size_t f) { return kHeaderSize + 8 + 8 + 1 + 4 + 4 + v * 12 + f * (12 + 1 + 4); }

std::string encode(const PosesFrame& m) {
  Writer w(BinaryKind::poses, kHeaderSize + 17 + m.parts.size() * 29);
  w.put(m.time);
  w.put(m.frame_no);
  w.put(static_cast<uint8_t>(m.parts.size()));
  for (const auto& p : m.parts) {
    w.put(p.position);
    w.put(p.orientation);
    w.put(static_cast<uint8_t>(p.status));
  }
  return w.take();
}

std::string encode(const IbsFrame& m) {
  const size_t nf = m.faces.size();
  if (m.region.size() != nf || m.weight.size() != nf)
    throw BisectorError("monitor: an IBS frame needs one region and one weight per face");
  if (m.level >= kLevels) throw BisectorError("monitor: IBS level " + std::to_string(m.level) + " is not 0..4");
  const size_t bytes = ibs_frame_bytes(m.vertices.size(), nf);
  check_size(bytes);
  Writer w(BinaryKind::ibs, bytes);
  w.put(m.time);
  w.put(m.frame_no);
  w.put(m.level);
  w.put(static_cast<uint32_t>(m.vertices.size()));
  w.put(static_cast<uint32_t>(nf));
  for (const auto& v : m.vertices) w.put(v);
  put_faces(w, m.faces, m.vertices.size());
  for (uint8_t r : m.region) {
    if (r >= kRegions[m.level]) throw BisectorError("monitor: region " + std::to_string(r) + " out of range at level " + std::to_string(m.level));
    w.put(r);
  }
  for (float x : m.weight) w.put(x);
  return w.take();
}

std::string encode(const MeshFrame& m) {
  const size_t bytes = kHeaderSize + 8 + m.vertices.size() * 12 + m.faces.size() * 12;
  check_size(bytes);
  Writer w(BinaryKind::mesh, bytes);
  w.put(static_cast<uint32_t>(m.vertices.size()));
  w.put(static_cast<uint32_t>(m.faces.size()));
  for (const auto& v : m.vertices) w.put(v);
  put_faces(w, m.faces, m.vertices.size());
  return w.take();
}

Result<BinaryMessage> decode_binary(std::string_view bytes) {
  try {
    Reader r(bytes);
    if (bytes.size() > kMaxBinaryBytes) r.fail("message of " + std::to_string(bytes.size()) + " bytes exceeds the limit");
    if (bytes.size() < kHeaderSize || std::memcmp(bytes.data(), kMagic.data(), kMagic.size()) != 0)
      r.fail("not a monitor frame (no BSMN header)");
    r.get<std::array<char, 4>>();
    const uint16_t version = r.get<uint16_t>();
    if (version != kSchemaVersion)
      r.fail("schema version " + std::to_string(version) + ", this build speaks " + std::to_string(kSchemaVersion));
    const uint16_t kind = r.get<uint16_t>();
    switch (static_cast<BinaryKind>(kind)) {
      case BinaryKind::poses: {
        PosesFrame m;
        m.time = r.get<double>();
        m.frame_no = r.get<uint64_t>();
        if (const uint8_t n = r.get<uint8_t>(); n != m.parts.size())
          r.fail("poses frame with " + std::to_string(n) + " parts, 15 expected");
        for (auto& p : m.parts) {
          p.position = r.vec3();
          for (float& q : p.orientation) q = r.finite();
          const uint8_t st = r.get<uint8_t>();
          if (st > static_cast<uint8_t>(kLastPartStatus)) r.fail("part status " + std::to_string(st) + " unknown");
          p.status = static_cast<PartStatus>(st);
        }
        if (!std::isfinite(m.time)) r.fail("time is not finite");
        r.expect_end();
        return BinaryMessage{std::move(m)};
      }
      case BinaryKind::ibs: {
        IbsFrame m;
        m.time = r.get<double>();
        m.frame_no = r.get<uint64_t>();
        m.level = r.get<uint8_t>();
        if (m.level >= kLevels) r.fail("IBS level " + std::to_string(m.level) + " is not 0..4");
        const uint32_t nv = r.get<uint32_t>();
        const uint32_t nf = r.get<uint32_t>();
        if (static_cast<uint64_t>(nv) * 12 + static_cast<uint64_t>(nf) * 17 != r.left())
          r.fail("IBS frame of " + std::to_string(nv) + " vertices and " + std::to_string(nf) + " faces needs " +
                 std::to_string(static_cast<uint64_t>(nv) * 12 + static_cast<uint64_t>(nf) * 17) + " bytes, " + std::to_string(r.left()) + " left");
        m.vertices.resize(nv);
        for (auto& v : m.vertices) v = r.vec3();
        m.faces = get_faces(r, nf, nv);
        m.region.resize(nf);
        for (uint8_t& g : m.region) {
          g = r.get<uint8_t>();
          if (g >= kRegions[m.level]) r.fail("region " + std::to_string(g) + " out of range at level " + std::to_string(m.level));
        }
        m.weight.resize(nf);
        for (float& x : m.weight) x = r.finite();
        r.expect_end();
        return BinaryMessage{std::move(m)};
      }
      case BinaryKind::mesh: {
        MeshFrame m;
        const uint32_t nv = r.count(12);
        m.vertices.resize(nv);
        const uint32_t nf = r.get<uint32_t>();
        if (static_cast<uint64_t>(nv) * 12 + static_cast<uint64_t>(nf) * 12 != r.left())
          r.fail("mesh of " + std::to_string(nv) + " vertices and " + std::to_string(nf) + " faces does not match the " + std::to_string(r.left()) + " bytes left");
        for (auto& v : m.vertices) v = r.vec3();
        m.faces = get_faces(r, nf, nv);
        r.expect_end();
        return BinaryMessage{std::move(m)};
      }
    }
    Reader::fail_at(6, "unknown frame kind " + std::to_string(kind));
  } catch (const DecodeError& d) {
    return d.e;
  }
}

Result<ClientMessage> parse_client_message(std::string_view text) {
  auto bad = [](const std::string& msg) { return Error{msg, "page message", {}, {}}; };
  if (text.size() > kMaxClientMessageBytes)
    return bad("message of " + std::to_string(text.size()) + " bytes exceeds the limit of " + std::to_string(kMaxClientMessageBytes));
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return bad("not valid JSON");
  if (!j.is_object()) return bad("not a JSON object");
  const auto type_it = j.find("type");
  if (type_it == j.end() || !type_it->is_string()) return bad("no string field \"type\"");
  const std::string type = type_it->get<std::string>();
  // Each type: its one integer field, its range; nothing else may be present.
  struct Spec {
    const char* type;
    const char* field;
    int64_t lo, hi;
  };
  static constexpr std::array<Spec, 3> specs = {{{"hello", "schema", 1, 1000},
                                                 {"set_level", "level", 0, kLevels - 1},
                                                 {"ping", "id", 0, int64_t{1} << 52}}};
  for (const Spec& s : specs) {
    if (type != s.type) continue;
    if (j.size() != 2) return bad(type + ": exactly the fields \"type\" and \"" + s.field + "\" are allowed");
    const auto f = j.find(s.field);
    if (f == j.end() || !f->is_number_integer()) return bad(type + ": field \"" + s.field + "\" must be an integer");
    const int64_t v = f->get<int64_t>();
    if (v < s.lo || v > s.hi)
      return bad(type + ": " + s.field + " " + std::to_string(v) + " is not in " + std::to_string(s.lo) + ".." + std::to_string(s.hi));
    if (type == "hello") return ClientMessage{ClientHello{static_cast<int>(v)}};
    if (type == "set_level") return ClientMessage{SetLevel{static_cast<int>(v)}};
    return ClientMessage{Ping{v}};
  }
  return bad("unknown message type \"" + type.substr(0, 40) + "\"");
}

bool valid_label(std::string_view s) {
  static const std::regex re("[A-Za-z][A-Za-z0-9_:.-]{0,63}");
  return std::regex_match(s.begin(), s.end(), re);
}

namespace {

// A review command's body: a JSON object with exactly `fields` (the first "id", an integer id).
Result<nlohmann::json> command_body(std::string_view body, const char* what,
                                    std::initializer_list<const char*> fields) {
  auto bad = [&](const std::string& msg) { return Error{msg, what, {}, {}}; };
  const nlohmann::json j = nlohmann::json::parse(body, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return bad("the body is not a JSON object");
  std::string names;
  for (const char* f : fields) names += std::string(names.empty() ? "" : ", ") + "\"" + f + "\"";
  if (j.size() != fields.size()) return bad("the body must have exactly the fields " + names);
  for (const char* f : fields)
    if (!j.contains(f)) return bad("the body lacks \"" + std::string(f) + "\" (exactly " + names + ")");
  const auto& id = j["id"];
  if (!id.is_number_integer() || id.get<int64_t>() < 1 || id.get<int64_t>() > (int64_t{1} << 62))
    return bad("id must be an integer 1..2^62 (a log entry's id)");
  return j;
}

}  // namespace

Result<PromoteRequest> parse_promote_request(std::string_view body) {
  auto j = command_body(body, "/api/promote", {"id", "label"});
  if (!j.ok()) return j.error();
  const auto& label = (*j)["label"];
  if (!label.is_string() || !valid_label(label.get<std::string>()))
    return Error{"label is a letter then up to 63 of A-Z a-z 0-9 _ : . -", "/api/promote", {}, {}};
  return PromoteRequest{(*j)["id"].get<int64_t>(), label.get<std::string>()};
}

Result<RejectRequest> parse_reject_request(std::string_view body) {
  auto j = command_body(body, "/api/reject", {"id", "reason"});
  if (!j.ok()) return j.error();
  auto bad = [](const std::string& msg) { return Error{msg, "/api/reject", {}, {}}; };
  const auto& reason = (*j)["reason"];
  if (!reason.is_string()) return bad("reason must be a string (empty: none given)");
  std::string r = reason.get<std::string>();
  if (r.size() > kMaxReasonBytes)
    return bad("reason of " + std::to_string(r.size()) + " bytes exceeds the limit of " + std::to_string(kMaxReasonBytes));
  for (unsigned char c : r)
    if (c < 0x20 || c == 0x7f) return bad("reason must not contain control characters");
  return RejectRequest{(*j)["id"].get<int64_t>(), std::move(r)};
}

}  // namespace bisector::monitor
