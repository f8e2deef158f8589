// `bisector import bvh BODY.bvh ... -o SESSION`: real motion capture into a session, as if the
// rig's sensors had recorded it.
#include <bisector/replay/bvh_import.h>

#include <cstdio>
#include <memory>

#include "commands.h"

namespace bisector::apps {
namespace {

struct ImportBvhArgs {
  replay::BvhImportRequest req;
  std::string scale = "auto";
  std::string up = "y";
  std::string floor = "auto";
  double mesh_scale = 0.0;
};

void run_import_bvh(ImportBvhArgs& a) {
  replay::BvhImportRequest& req = a.req;
  if (a.scale != "auto") {
    try {
      size_t used = 0;
      const double s = std::stod(a.scale, &used);
      if (used != a.scale.size() || !(s > 0)) throw std::invalid_argument("scale");
      req.options.scale = s;
    } catch (const std::exception&) {
      throw BisectorError(
          "--scale must be a positive number (metres per BVH unit) or 'auto', "
          "not '" +
          a.scale + "'");
    }
  }
  if (a.up != "y" && a.up != "z") throw BisectorError("--up must be y or z, not '" + a.up + "'");
  req.options.up = a.up[0];
  if (a.floor != "auto") {
    try {
      size_t used = 0;
      req.options.floor = std::stod(a.floor, &used);
      if (used != a.floor.size()) throw std::invalid_argument("floor");
    } catch (const std::exception&) {
      throw BisectorError("--floor must be a number (BVH units along the up axis) or 'auto'");
    }
  }
  if (a.mesh_scale > 0) req.mesh_scale = a.mesh_scale;
  auto rep = replay::import_bvh_session(req);
  if (!rep) throw BisectorError(rep.error());
  std::printf("%s -> %s\n", req.bvh_path.c_str(), req.output.c_str());
  std::printf("  mapping   %s\n", rep->map_name.c_str());
  std::printf("  scale     %.6f m/unit (%s)\n", rep->scale, rep->scale_reason.c_str());
  std::printf("  height    %.3f m (rest pose)\n", rep->height);
  std::printf("  floor     %.4f units along %s\n", rep->floor, a.up.c_str());
  std::printf("  frames    %d (from BVH frame %d%s)\n", rep->frames, rep->first_frame,
              rep->first_frame > 0 ? ", leading T-pose dropped" : "");
  std::printf("  samples   %llu%s\n", static_cast<unsigned long long>(rep->samples),
              rep->object ? " (body + object)" : " (body only)");
  if (rep->annotation) std::printf("  segment   id %u\n", *rep->annotation);
}

}  // namespace

void register_import(CLI::App& app) {
  auto* imp = app.add_subcommand("import", "Import recordings from other formats into sessions");
  imp->require_subcommand(1);
  auto args = std::make_shared<ImportBvhArgs>();
  auto* bvh = imp->add_subcommand(
      "bvh",
      "Import a BVH motion-capture clip (e.g. the CMU database) as a session: each of the 14 "
      "body sensors of the rig records what it would have read had it been strapped to the "
      "subject. Joints are mapped to bones by a built-in table for the two CMU conventions "
      "(recognised from the joint names) or by --map. Bone lengths, radii and the subject's "
      "height in the session's rig come from the skeleton. A leading T-pose frame that jumps "
      "to the motion is dropped.");
  bvh->add_option("BODY.bvh", args->req.bvh_path, "The BVH file to import")
      ->required()
      ->check(CLI::ExistingFile);
  bvh->add_option("-o,--output", args->req.output, "The session file to write (overwritten)")
      ->required();
  bvh->add_option("--object-track", args->req.object_track,
                  "CSV of the object's pose per BVH frame, header row "
                  "'frame,x,y,z,qw,qx,qy,qz' (BVH frame index; position in the BVH's units and "
                  "axes; orientation in the same world frame). Frames without a row record the "
                  "object sensors as missing. Needs --object-mesh")
      ->check(CLI::ExistingFile);
  bvh->add_option("--object-mesh", args->req.object_mesh,
                  "The object's mesh (any format assimp reads), stored in the session's rig "
                  "with the default rig's two object sensors")
      ->check(CLI::ExistingFile);
  bvh->add_option("--mesh-scale", args->mesh_scale,
                  "Metres per mesh unit (default: the default rig's object mesh scale)");
  bvh->add_option("--label", args->req.label,
                  "Store a labelled segment: CLASS for the whole clip, or CLASS:FIRST-LAST for "
                  "BVH frames FIRST..LAST (e.g. pick_up:120-480)");
  bvh->add_option("--map", args->req.map_path,
                  "Joint-to-bone mapping table (TOML; see config/bvh/cmu-motionbuilder.toml for "
                  "the format). Default: recognise the CMU convention from the joint names");
  bvh->add_option("--scale", args->scale,
                  "Metres per BVH unit, or 'auto': the common unit (m, cm, mm, inch, CMU's "
                  "0.0254/0.45 m) that gives the rest skeleton an adult's height")
      ->capture_default_str();
  bvh->add_option("--up", args->up, "The BVH's up axis: y (CMU, most files) or z")
      ->capture_default_str();
  bvh->add_option("--floor", args->floor,
                  "Floor height in BVH units along the up axis, or 'auto': where the planted "
                  "feet rest (their cylinders touching the floor)")
      ->capture_default_str();
  bvh->add_flag("--keep-first", args->req.options.keep_first,
                "Keep BVH frame 0 even when it is a rest/T-pose frame discontinuous with the "
                "motion (by default such a frame is dropped)");
  bvh->callback([args] { run_import_bvh(*args); });
}

}  // namespace bisector::apps
