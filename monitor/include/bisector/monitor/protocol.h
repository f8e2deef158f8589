// The monitor's message schema (docs/monitor.md), version kSchemaVersion: binary frames for the
// volume (bone poses, the IBS, the object mesh), JSON text for the rest, and the page's
// messages and review commands to the server, validated here. No network code: the fuzz target links this alone.
#pragma once

#include <bisector/result.h>

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace bisector::monitor {

/// Bumped on any change of a binary layout or of a JSON message's fields.
inline constexpr uint16_t kSchemaVersion = 2;
/// Every binary frame starts with these 4 bytes, then u16 version, u16 kind (little-endian).
inline constexpr std::array<char, 4> kMagic = {'B', 'S', 'M', 'N'};
inline constexpr size_t kHeaderSize = 8;
/// Largest binary frame decode_binary accepts (and the encoders produce).
inline constexpr size_t kMaxBinaryBytes = 8u << 20;
/// Largest message the page may send; longer ones close its connection.
inline constexpr size_t kMaxClientMessageBytes = 4096;

enum class BinaryKind : uint16_t { poses = 1, ibs = 2, mesh = 3 };

/// Per-bone (and the object's) state in a poses frame. With a pose: ok, distorted (the
/// device flagged field distortion; used as it is), held (this frame's reading was missing, out
/// of range or rejected: the last pose, for a few frames). Without one: missing (no reading),
/// out_of_range (outside the tracker's motion box), invalid (a pose the assembler rejected: NaN,
/// non-unit, out of the volume).
enum class PartStatus : uint8_t { ok = 0, missing = 1, distorted = 2, held = 3, out_of_range = 4, invalid = 5 };
inline constexpr PartStatus kLastPartStatus = PartStatus::invalid;
std::string_view part_status_name(PartStatus s);
/// Whether a part in this state has a pose to draw.
inline bool has_pose(PartStatus s) { return s == PartStatus::ok || s == PartStatus::distorted || s == PartStatus::held; }

struct PartPose {
  std::array<float, 3> position{};        ///< m, world
  std::array<float, 4> orientation{1, 0, 0, 0};  ///< w, x, y, z (unit)
  PartStatus status = PartStatus::missing;
};

/// kind 1: one rig frame. Layout after the header: f64 time, u64 frame_no, u8 count (15: the
/// 14 bones in Bone order, then the object), then per part 3 f32 position, 4 f32 quaternion
/// (w x y z), u8 status. 8 + 17 + 15 * 29 = 460 bytes.
struct PosesFrame {
  double time = 0.0;
  uint64_t frame_no = 0;
  std::array<PartPose, 15> parts{};
};

/// kind 2: one frame's IBS, decimated to a byte budget. After the header: f64 time, u64
/// frame_no, u8 level (0..4), u32 vertex count V, u32 face count F, then V * 3 f32 (world m),
/// F * 3 u32 vertex indices, F u8 body region (at `level`), F f32 weight (normalised, max 1).
struct IbsFrame {
  double time = 0.0;
  uint64_t frame_no = 0;
  uint8_t level = 0;
  std::vector<std::array<float, 3>> vertices;
  std::vector<std::array<uint32_t, 3>> faces;
  std::vector<uint8_t> region;
  std::vector<float> weight;
};

/// kind 3: the object's mesh in object coordinates: u32 V, u32 F, V * 3 f32, F * 3 u32.
struct MeshFrame {
  std::vector<std::array<float, 3>> vertices;
  std::vector<std::array<uint32_t, 3>> faces;
};

/// The encoded size of an IBS frame with v vertices and f faces.
size_t ibs_frame_bytes(size_t v, size_t f);

std::string encode(const PosesFrame& m);
/// Throws BisectorError if the frame breaks the limits (index out of range, too large).
std::string encode(const IbsFrame& m);
std::string encode(const MeshFrame& m);

using BinaryMessage = std::variant<PosesFrame, IbsFrame, MeshFrame>;
/// Decodes and validates any binary frame: magic, version, kind, lengths that match exactly,
/// finite numbers, indices in range, level and regions in range. Errors name the byte offset.
Result<BinaryMessage> decode_binary(std::string_view bytes);

// ---- the page's messages to the server (JSON text) ----

/// {"type":"hello","schema":1}: the page says which schema it speaks.
struct ClientHello { int schema = 0; };
/// {"type":"set_level","level":L}: colour (and send) the IBS by body region at level L (0..4).
struct SetLevel { int level = 0; };
/// {"type":"ping","id":N}: answered with {"type":"pong","id":N}.
struct Ping { int64_t id = 0; };

using ClientMessage = std::variant<ClientHello, SetLevel, Ping>;
/// Validates size (<= kMaxClientMessageBytes), JSON syntax, the type, every field's presence,
/// type and range, and that no unknown field is present. The error says what was wrong.
Result<ClientMessage> parse_client_message(std::string_view text);

// ---- the review's commands (bodies of HTTP POSTs to /api/, JSON objects) ----

/// A class label the page may write: a letter, then up to 63 of A-Z a-z 0-9 _ : . -
bool valid_label(std::string_view s);
/// Longest reason the page may give for a rejection.
inline constexpr size_t kMaxReasonBytes = 500;

/// POST /api/promote {"id":N,"label":"L"}: what `bisector db promote N --class L` does.
struct PromoteRequest {
  int64_t id = 0;
  std::string label;
};
/// POST /api/reject {"id":N,"reason":"..."}: what `bisector db reject N --reason ...` does.
struct RejectRequest {
  int64_t id = 0;
  std::string reason;  ///< may be empty; printable text (no control characters)
};
/// Validate a body: a JSON object with exactly these fields, `id` an integer 1..2^62, the
/// label valid_label, the reason a string of at most kMaxReasonBytes without control
/// characters. The error says what was wrong.
Result<PromoteRequest> parse_promote_request(std::string_view body);
Result<RejectRequest> parse_reject_request(std::string_view body);

}  // namespace bisector::monitor
