// Internal: the method families' factories and the byte helpers their blobs share.
#pragma once

#include <bisector/recognizer/methods.h>

#include <bit>
#include <cstring>

namespace bisector::recognizer::detail {

static_assert(std::endian::native == std::endian::little, "blobs are written little-endian");

std::unique_ptr<FeatureMethod> make_ibs_method(std::string_view name, const PipelineConfig& cfg);
std::unique_ptr<FeatureMethod> make_baseline_method(std::string_view name,
                                                    const PipelineConfig& cfg);

/// Appends raw bytes of trivially copyable values.
template <typename T>
void put(std::vector<uint8_t>& out, const T& v) {
  const auto* p = reinterpret_cast<const uint8_t*>(&v);
  out.insert(out.end(), p, p + sizeof(T));
}

/// Bounds-checked reader over a blob.
struct Reader {
  const uint8_t* data;
  size_t size;
  size_t pos = 0;
  template <typename T>
  bool get(T& v) {
    if (size - pos < sizeof(T)) return false;
    std::memcpy(&v, data + pos, sizeof(T));
    pos += sizeof(T);
    return true;
  }
  bool get_floats(float* dst, size_t n) {
    if ((size - pos) / sizeof(float) < n) return false;
    std::memcpy(dst, data + pos, n * sizeof(float));
    pos += n * sizeof(float);
    return true;
  }
};

inline Error blob_error(const std::string& what, size_t offset) {
  return Error{what, "feature blob", offset, {}};
}

}  // namespace bisector::recognizer::detail
