// The method table, blob encodings and the baselines' joints.
#include <bisector/recognizer/methods.h>

#include "methods_internal.h"

#include <cmath>
#include <sstream>

namespace bisector::recognizer {

using detail::blob_error;
using detail::put;
using detail::Reader;

namespace {
constexpr uint8_t kIbsBlob = 'F';
constexpr uint8_t kVectorBlob = 'B';
constexpr uint8_t kBlobVersion = 1;
// IBS feature blobs: version 2 appends object_in_body (a flag and 3 floats); version 1 blobs
// (databases indexed before it) still decode, without it.
constexpr uint8_t kIbsBlobVersion = 2;
}  // namespace

const std::vector<std::string>& method_names() {
  static const std::vector<std::string> names = {"multi_pfh", "multi",     "pfh",      "multi_pfh_rel",
                                                 "pos",       "rela_coor", "rela_dis", "rela_trans"};
  return names;
}

std::unique_ptr<FeatureMethod> make_method(std::string_view name, const PipelineConfig& cfg) {
  if (auto m = detail::make_ibs_method(name, cfg)) return m;
  if (auto m = detail::make_baseline_method(name, cfg)) return m;
  std::string known;
  for (const auto& n : method_names()) known += (known.empty() ? "" : ", ") + n;
  throw BisectorError("unknown feature method '" + std::string(name) + "' (known: " + known + ")");
}

std::vector<std::string> parse_method_list(const std::string& list) {
  if (list == "all" || list.empty()) return method_names();
  std::vector<std::string> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    bool known = false;
    for (const auto& n : method_names()) known = known || n == item;
    if (!known) make_method(item, PipelineConfig{});  // throws with the list of names
    out.push_back(item);
  }
  return out;
}

std::array<Eigen::Vector3d, kJointCount> body_joints(const RigFrame& frame, const RigConfig& rig) {
  std::array<Eigen::Vector3d, kJointCount> j;
  for (int b = 0; b < kBoneCount; ++b) j[b] = frame.bones[b].position;
  const Bone ends[] = {Bone::head, Bone::left_hand, Bone::right_hand, Bone::left_foot,
                       Bone::right_foot};
  for (int k = 0; k < 5; ++k)
    j[kBoneCount + k] = frame.bone(ends[k]).apply(Eigen::Vector3d(0, rig.bone(ends[k]).length, 0));
  return j;
}

std::vector<float> FeatureMethod::flatten(const pipeline::FrameFeature&) const { return {}; }

std::vector<uint8_t> FeatureMethod::encode(const MethodFrame& f) const {
  if (uses_ibs() && f.ibs) return encode_frame_feature(*f.ibs);
  std::vector<uint8_t> out;
  put(out, kVectorBlob);
  put(out, kBlobVersion);
  put(out, static_cast<uint32_t>(f.flat.size()));
  for (float v : f.flat) put(out, v);
  return out;
}

Result<MethodFrame> FeatureMethod::decode(const uint8_t* data, size_t size) const {
  MethodFrame f;
  if (uses_ibs()) {
    auto ff = decode_frame_feature(data, size);
    if (!ff.ok()) return ff.error();
    f.valid = ff->valid;
    f.flat = flatten(*ff);
    f.ibs = std::move(ff.value());
    return f;
  }
  Reader r{data, size};
  uint8_t kind = 0, version = 0;
  uint32_t n = 0;
  if (!r.get(kind) || kind != kVectorBlob) return blob_error("not a state-vector blob", 0);
  if (!r.get(version) || version != kBlobVersion)
    return blob_error("unknown state-vector blob version", 1);
  if (!r.get(n)) return blob_error("truncated state-vector blob", r.pos);
  if (static_cast<int>(n) != dim())
    return blob_error("state vector has " + std::to_string(n) + " floats, method " + name() +
                          " expects " + std::to_string(dim()),
                      2);
  f.flat.resize(n);
  if (!r.get_floats(f.flat.data(), n)) return blob_error("truncated state-vector blob", r.pos);
  if (r.pos != size) return blob_error("trailing bytes after the state vector", r.pos);
  f.valid = true;
  return f;
}

std::vector<uint8_t> encode_frame_feature(const pipeline::FrameFeature& f) {
  std::vector<uint8_t> out;
  out.reserve(64 + 4 * (88 + pipeline::kPfhBins));
  put(out, kIbsBlob);
  put(out, kIbsBlobVersion);
  put(out, static_cast<uint8_t>(f.valid));
  put(out, f.time);
  put(out, f.frame_no);
  for (int r = 0; r < pipeline::kLevelCount; ++r) {
    put(out, static_cast<uint16_t>(f.V[r].size()));
    for (float v : f.V[r]) put(out, v);
  }
  for (float v : f.pfh) put(out, v);
  const auto& s = f.ibs;
  for (int v : {s.body_sites, s.culled_sites, s.object_sites, s.shell_sites, s.ridges})
    put(out, static_cast<int32_t>(v));
  put(out, s.area);
  put(out, s.weight);
  put(out, static_cast<uint8_t>(f.object_in_body_valid));
  for (float v : f.object_in_body) put(out, v);
  return out;
}

Result<pipeline::FrameFeature> decode_frame_feature(const uint8_t* data, size_t size) {
  Reader r{data, size};
  pipeline::FrameFeature f;
  uint8_t kind = 0, version = 0, valid = 0;
  if (!r.get(kind) || kind != kIbsBlob) return blob_error("not an IBS feature blob", 0);
  if (!r.get(version) || version < 1 || version > kIbsBlobVersion)
    return blob_error("unknown IBS feature blob version", 1);
  if (!r.get(valid) || !r.get(f.time) || !r.get(f.frame_no))
    return blob_error("truncated IBS feature blob", r.pos);
  f.valid = valid != 0;
  for (int level = 0; level < pipeline::kLevelCount; ++level) {
    uint16_t n = 0;
    const size_t at = r.pos;
    if (!r.get(n)) return blob_error("truncated IBS feature blob", at);
    if (n != 0 && n != pipeline::kLevelSizes[level])
      return blob_error("level " + std::to_string(level) + " has " + std::to_string(n) +
                            " regions, expected " + std::to_string(pipeline::kLevelSizes[level]),
                        at);
    f.V[level].resize(n);
    if (!r.get_floats(f.V[level].data(), n)) return blob_error("truncated IBS feature blob", r.pos);
  }
  if (!r.get_floats(f.pfh.data(), pipeline::kPfhBins))
    return blob_error("truncated PFH in IBS feature blob", r.pos);
  int32_t v[5];
  for (auto& x : v)
    if (!r.get(x)) return blob_error("truncated IBS summary", r.pos);
  f.ibs.body_sites = v[0], f.ibs.culled_sites = v[1], f.ibs.object_sites = v[2];
  f.ibs.shell_sites = v[3], f.ibs.ridges = v[4];
  if (!r.get(f.ibs.area) || !r.get(f.ibs.weight)) return blob_error("truncated IBS summary", r.pos);
  if (version >= 2) {
    uint8_t has = 0;
    if (!r.get(has) || !r.get_floats(f.object_in_body.data(), 3))
      return blob_error("truncated object position in IBS feature blob", r.pos);
    f.object_in_body_valid = has != 0;
  }
  if (r.pos != size) return blob_error("trailing bytes after the IBS feature", r.pos);
  if (!f.valid) f.invalid_reason = "stored as invalid";
  return f;
}

std::vector<uint8_t> pack_blobs(const std::vector<std::vector<uint8_t>>& blobs) {
  std::vector<uint8_t> out;
  put(out, static_cast<uint32_t>(blobs.size()));
  for (const auto& b : blobs) {
    put(out, static_cast<uint32_t>(b.size()));
    out.insert(out.end(), b.begin(), b.end());
  }
  return out;
}

Result<std::vector<std::vector<uint8_t>>> unpack_blobs(const uint8_t* data, size_t size) {
  Reader r{data, size};
  uint32_t n = 0;
  if (!r.get(n)) return blob_error("truncated key-frame list", 0);
  std::vector<std::vector<uint8_t>> out;
  for (uint32_t i = 0; i < n; ++i) {
    uint32_t len = 0;
    const size_t at = r.pos;
    if (!r.get(len) || size - r.pos < len)
      return blob_error("key-frame " + std::to_string(i) + " is truncated", at);
    out.emplace_back(data + r.pos, data + r.pos + len);
    r.pos += len;
  }
  if (r.pos != size) return blob_error("trailing bytes after the key-frame list", r.pos);
  return out;
}

}  // namespace bisector::recognizer
