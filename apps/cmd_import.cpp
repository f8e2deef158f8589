// `bisector import bvh BODY.bvh ... -o SESSION`: real motion capture into a session, as if the
// rig's sensors had recorded it. `bisector prop BODY.bvh ...`: an object for a body-only
// capture, scripted from the motion (synth/prop.h), written as the track and mesh that
// `import bvh` takes (and, with --session, imported at once).
#include <bisector/pipeline/plausibility.h>
#include <bisector/replay/bvh_import.h>
#include <bisector/replay/session.h>
#include <bisector/synth/prop.h>
#include <bisector/text_file.h>

#include <spdlog/spdlog.h>

#include <cstdio>
#include <memory>

#include "commands.h"

namespace bisector::apps {
namespace {

// How to read a BVH file: shared by `import bvh` and `prop`.
struct BvhReadArgs {
  std::string scale = "auto";
  std::string up = "y";
  std::string floor = "auto";
  std::string map;
  bool keep_first = false;

  void add_to(CLI::App* cmd) {
    cmd->add_option("--map", map,
                    "Joint-to-bone mapping table (TOML; see config/bvh/cmu-motionbuilder.toml for "
                    "the format). Default: recognise the CMU convention from the joint names");
    cmd->add_option("--scale", scale,
                    "Metres per BVH unit, or 'auto': the common unit (m, cm, mm, inch, CMU's "
                    "0.0254/0.45 m) that gives the rest skeleton an adult's height")
        ->capture_default_str();
    cmd->add_option("--up", up, "The BVH's up axis: y (CMU, most files) or z")->capture_default_str();
    cmd->add_option("--floor", floor,
                    "Floor height in BVH units along the up axis, or 'auto': where the planted "
                    "feet rest (their cylinders touching the floor)")
        ->capture_default_str();
    cmd->add_flag("--keep-first", keep_first,
                  "Keep BVH frame 0 even when it is a rest/T-pose frame discontinuous with the "
                  "motion (by default such a frame is dropped)");
  }

  replay::BvhImportOptions options() const {
    replay::BvhImportOptions o;
    if (scale != "auto") {
      try {
        size_t used = 0;
        const double s = std::stod(scale, &used);
        if (used != scale.size() || !(s > 0)) throw std::invalid_argument("scale");
        o.scale = s;
      } catch (const std::exception&) {
        throw BisectorError(
            "--scale must be a positive number (metres per BVH unit) or 'auto', not '" + scale + "'");
      }
    }
    if (up != "y" && up != "z") throw BisectorError("--up must be y or z, not '" + up + "'");
    o.up = up[0];
    if (floor != "auto") {
      try {
        size_t used = 0;
        o.floor = std::stod(floor, &used);
        if (used != floor.size()) throw std::invalid_argument("floor");
      } catch (const std::exception&) {
        throw BisectorError("--floor must be a number (BVH units along the up axis) or 'auto'");
      }
    }
    o.keep_first = keep_first;
    if (!map.empty()) o.map = *replay::load_bvh_map(map);
    return o;
  }
};

struct ImportBvhArgs {
  replay::BvhImportRequest req;
  BvhReadArgs read;
  double mesh_scale = 0.0;
  bool strict = false;
};

// Imports, prints what was assumed, and checks the object against the body: implausible
// objects are warned about (or, with `strict`, refused and the session removed).
void import_and_check(replay::BvhImportRequest req, bool strict) {
  auto rep = replay::import_bvh_session(req);
  if (!rep) throw BisectorError(rep.error());
  std::printf("%s -> %s\n", req.bvh_path.c_str(), req.output.c_str());
  std::printf("  mapping   %s\n", rep->map_name.c_str());
  std::printf("  scale     %.6f m/unit (%s)\n", rep->scale, rep->scale_reason.c_str());
  std::printf("  height    %.3f m (rest pose)\n", rep->height);
  std::printf("  floor     %.4f units along %c\n", rep->floor, req.options.up);
  std::printf("  frames    %d (from BVH frame %d%s)\n", rep->frames, rep->first_frame,
              rep->first_frame > 0 ? ", leading T-pose dropped" : "");
  std::printf("  samples   %llu%s\n", static_cast<unsigned long long>(rep->samples),
              rep->object ? " (body + object)" : " (body only)");
  for (uint32_t id : rep->annotations) std::printf("  segment   id %u\n", id);
  if (!rep->object) return;
  std::printf("  mesh      %.6f m/unit (%s)\n", rep->mesh_scale, rep->mesh_scale_reason.c_str());
  auto s = replay::read_session(req.output);
  if (!s) throw BisectorError(s.error());
  auto check = pipeline::check_object_plausibility(s->session.rig, s->session.samples);
  if (!check) throw BisectorError(check.error());
  std::printf("  object    %.2f m across, pelvis inside it in %.0f%% of %d frames\n", check->size,
              100.0 * check->body_inside, check->frames);
  for (const std::string& w : check->warnings) spdlog::warn("{}: {}", req.output, w);
  if (strict && !check->warnings.empty()) {
    std::remove(req.output.c_str());
    throw BisectorError(req.output + ": refused (--strict): " + check->warnings.front());
  }
}

void run_import_bvh(ImportBvhArgs& a) {
  a.req.options = a.read.options();
  if (a.mesh_scale > 0) a.req.mesh_scale = a.mesh_scale;
  import_and_check(a.req, a.strict);
}

struct PropArgs {
  std::string bvh;
  BvhReadArgs read;
  synth::PropRequest req;
  std::string kind = "carry", hands = "both", foot = "auto";
  double scale = 0.0;
  std::string prefix, session;
  std::vector<std::string> labels;
  std::string subject;
  bool strict = false;
};

void write_file(const std::string& path, const std::string& text) {
  if (auto st = write_text_file(path, text); !st) throw BisectorError(st.error());
}

void run_prop(PropArgs& a) {
  a.req.kind = *synth::parse_prop_kind(a.kind);
  a.req.hands = *synth::parse_prop_hands(a.hands);
  a.req.foot = *synth::parse_prop_foot(a.foot);
  if (a.scale > 0) {
    a.req.fit = false;
    a.req.scale = a.scale;
  }
  const replay::BvhImportOptions opt = a.read.options();
  auto clip = replay::load_bvh(a.bvh);
  if (!clip) throw BisectorError(clip.error());
  auto imp = replay::BvhImporter::create(*clip, opt);
  if (!imp) throw BisectorError(imp.error());
  auto prop = synth::make_prop(*imp, a.req);
  if (!prop) throw BisectorError(Error{prop.error().message, a.bvh, {}, {}});
  const std::string track = a.prefix + ".track.csv", mesh = a.prefix + ".obj";
  write_file(track, synth::prop_track_csv(*imp, *prop));
  write_file(mesh, synth::prop_mesh_obj(*imp, *prop));
  const synth::PropReport& r = prop->report;
  std::printf("%s: %s %s -> %s, %s\n", a.bvh.c_str(), a.kind.c_str(), a.req.object.c_str(),
              track.c_str(), mesh.c_str());
  std::printf("  scale        %.3f of the dataset's %s%s\n", r.scale, a.req.object.c_str(),
              a.req.fit ? " (fitted to the motion)" : "");
  if (a.req.kind == synth::PropKind::carry)
    std::printf("  held         hand gap at most %.1f mm; released %.1f mm from where it comes to rest\n",
                1000 * r.max_hand_gap, 1000 * r.release_jump);
  if (a.req.kind == synth::PropKind::obstacle)
    std::printf("  clearance    %.1f mm (the body's closest approach)\n", 1000 * r.clearance);
  std::printf("  penetration  %.1f mm%s%s\n", 1000 * r.max_penetration,
              r.penetration_bone.empty() ? "" : (" (" + r.penetration_bone).c_str(),
              r.penetration_bone.empty() ? "" : (", frame " + std::to_string(r.penetration_frame) + ")").c_str());
  std::printf("  lowest point %.1f mm above the floor\n", 1000 * r.lowest_point);
  for (const std::string& n : r.notes) std::printf("  note         %s\n", n.c_str());
  if (a.session.empty()) return;
  replay::BvhImportRequest req;
  req.bvh_path = a.bvh;
  req.output = a.session;
  req.options = opt;
  req.object_track = track;
  req.object_mesh = mesh;
  req.labels = a.labels;
  req.subject = a.subject;
  req.object_name = a.req.object;
  import_and_check(req, a.strict);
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
      "to the motion is dropped. With an object, the object is checked against the body: a "
      "mesh over 3 m across, or with the body inside it for most frames, is warned about "
      "(--strict: refused). Body-only clips get an object from `bisector prop`.");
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
                  "Metres per mesh unit. DEFAULT: THE BVH'S OWN SCALE, i.e. the mesh is taken to "
                  "be in the same units as the BVH and the track (as `bisector prop` writes "
                  "it). A mesh in metres (config/objects/*.obj) needs --mesh-scale 1");
  bvh->add_option("--label", args->req.labels,
                  "Store a labelled segment: CLASS for the whole clip, or CLASS:FIRST-LAST for "
                  "BVH frames FIRST..LAST (e.g. pick_up:120-480); may be repeated");
  bvh->add_option("--object-name", args->req.object_name,
                  "The object's name in the session, which the recognizer matches templates by "
                  "(default: the mesh file's stem)");
  bvh->add_option("--subject", args->req.subject, "The subject's name (default: the file's stem)");
  bvh->add_flag("--strict", args->strict,
                "Refuse (and remove the session) when the object is implausible for the body");
  args->read.add_to(bvh);
  bvh->callback([args] { run_import_bvh(*args); });
}

void register_prop(CLI::App& app) {
  auto a = std::make_shared<PropArgs>();
  auto* cmd = app.add_subcommand(
      "prop",
      "Give a body-only capture (BVH) an object, scripted from its motion, and write the object "
      "track CSV and mesh that `import bvh` takes (PREFIX.track.csv, PREFIX.obj, in the BVH's "
      "units). Kinds: 'carry': the object rests on the floor (or on a support at the hands' "
      "height) until --frame, where it lies between the hands; it moves rigidly with them until "
      "--release and rests where it is let go. 'obstacle': it lies on the floor under the swing "
      "foot at --frame, across the walk. 'seat': it stands under the thighs at --frame (a "
      "seated frame). The object is one of the dataset's (box, tube, chair, ...), scaled to the "
      "motion unless --object-scale is given. The report says how well body and object agree (hand "
      "gap, penetration, clearance). With --session, the clip is imported with it at once.\n"
      "Example: bisector prop 115_02.bvh --kind carry --object box --frame 130 --release 290 "
      "-o /tmp/115_02 --session 115_02.bsn --label pick_up:60-200 --label put_down:220-360");
  cmd->add_option("BODY.bvh", a->bvh, "The BVH clip")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", a->prefix, "Prefix of the files written: PREFIX.track.csv, PREFIX.obj")
      ->required();
  cmd->add_option("--kind", a->kind, "carry, obstacle or seat")->capture_default_str();
  cmd->add_option("--object", a->req.object, "The dataset object (bisector synth's names)")
      ->capture_default_str();
  cmd->add_option("--frame", a->req.frame,
                  "BVH frame: carry, the hands take the object; obstacle, the swing foot is over "
                  "it; seat, the subject is seated")
      ->required();
  cmd->add_option("--release", a->req.release, "carry: the BVH frame the hands let go (default: held to the end)");
  cmd->add_option("--hands", a->hands, "carry: both, left or right")->capture_default_str();
  cmd->add_option("--foot", a->foot, "obstacle: the swing foot, auto (the higher one), left or right")
      ->capture_default_str();
  cmd->add_option("--object-scale", a->scale, "Scale of the dataset object (default: fitted to the motion)");
  cmd->add_option("--session", a->session, "Also import the clip with the prop into this session");
  cmd->add_option("--label", a->labels, "With --session: CLASS:FIRST-LAST segments (BVH frames); may be repeated");
  cmd->add_option("--subject", a->subject, "With --session: the subject's name (default: the file's stem)");
  cmd->add_flag("--strict", a->strict, "With --session: refuse an implausible object");
  a->read.add_to(cmd);
  cmd->callback([a] { run_prop(*a); });
}

}  // namespace bisector::apps
