// From the pipeline's types to the monitor's messages (protocol.h).
#pragma once

#include <bisector/monitor/protocol.h>
#include <bisector/pipeline/body_model.h>
#include <bisector/pipeline/feature.h>
#include <bisector/pipeline/object_model.h>
#include <bisector/rig.h>
#include <bisector/sample.h>

#include <nlohmann/json_fwd.hpp>

namespace bisector::monitor {

/// A part's state on the page from its validity and what its sensor reported (RigFrame::part_status).
PartStatus part_status(bool valid, SensorStatus reported);
PosesFrame poses_frame(const RigFrame& f);
/// The IBS of `a`, coloured by the body region (at `level`) of each ridge's body site, its
/// polygons fanned into triangles. Over `byte_budget` encoded bytes, the ridges of least
/// weight are left out until it fits.
IbsFrame ibs_frame(const pipeline::FrameIbs& a, const pipeline::BodyModel& body, int level, size_t byte_budget);
/// At most `max_faces` faces (every k-th, when the mesh has more).
MeshFrame mesh_frame(const pipeline::TriangleMesh& m, size_t max_faces = 40000);
/// {"name", "bones": [{"name","length","radius"}...], "object": name or null}: what the page
/// needs to draw the body's cylinders (bone-local +y, from 0 to length).
nlohmann::json rig_json(const RigConfig& rig);

}  // namespace bisector::monitor
