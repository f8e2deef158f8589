// The IBS of one frame for people and other programs: a PLY of the body and object samples
// and the IBS faces coloured by body region (MeshLab, Blender), and the frame's feature as
// JSON. Used by `bisector ibs`.
#pragma once

#include <bisector/pipeline/body_model.h>
#include <bisector/pipeline/feature.h>
#include <bisector/result.h>

#include <array>
#include <cstdint>
#include <string>

namespace bisector::viz {

using Rgb8 = std::array<uint8_t, 3>;

/// A distinct colour for each of up to 38 body regions (golden-ratio hues; `label` >= 0).
Rgb8 region_colour(int label);

/// ASCII PLY: vertices are the body samples (grey), the object samples (blue) and the IBS
/// vertices (white), in that order; one face per IBS ridge with its colour, weight and body
/// region at hierarchy `level` (0-based, 0..4). Errors name the file.
Status write_ibs_ply(const std::string& path, const pipeline::FrameIbs& a,
                     const pipeline::BodyModel& body, int level);

/// The feature as one JSON object: valid, invalid_reason, time, frame_no, levels (per level
/// the region count and V by region name), pfh (125 bins) and the IBS summary. Errors name
/// the file.
Status write_feature_json(const std::string& path, const pipeline::FrameFeature& f);
/// The same JSON as a string (pretty-printed, two-space indent, ending in a newline).
std::string feature_json(const pipeline::FrameFeature& f);

}  // namespace bisector::viz
