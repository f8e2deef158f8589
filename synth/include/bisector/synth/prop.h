// Props for body-only captures (`bisector prop`): an object that a BVH clip's subject could have
// handled, scripted from the body's own motion, so that body-only mocap (the CMU database, a
// lab's own subjects) becomes a body-object session the recognizer can be measured on.
//
// Three kinds, each built from one of the dataset's objects (objects.h) and placed by
// the motion itself:
//  - carry:    the object rests on the floor (or on a support at the hands' height: a shelf, a
//              table) until the grasp frame, where it sits between the hands (two hands: its
//              two-handed grasp points on the hands' inner surfaces; one hand: its one-hand
//              grasp under the palm); it then moves rigidly with the hands until the release
//              frame, and rests where it was let go, levelled and on the floor or a support.
//  - obstacle: the object lies on the floor under the swing foot at the crossing frame, across
//              the direction of travel.
//  - seat:     the object stands under the thighs at the seated frame, its top at their height.
// With `fit`, the object is scaled uniformly to the motion (the hands' span, the seat's height,
// the foot's clearance), so that real contact is neither a gap nor a penetration; the report
// says what was assumed and how well the body and the object agree.
#pragma once

#include <bisector/replay/bvh_import.h>
#include <bisector/result.h>
#include <bisector/sample.h>
#include <bisector/synth/objects.h>

#include <string>
#include <vector>

namespace bisector::synth {

enum class PropKind { carry, obstacle, seat };
enum class PropHands { both, left, right };
enum class PropFoot { automatic, left, right };

struct PropRequest {
  PropKind kind = PropKind::carry;
  std::string object = "box";  ///< a dataset object (object_names())
  /// carry: the frame the hands take the object; obstacle: the frame the swing foot is over it;
  /// seat: a frame of the subject seated. BVH frame numbers.
  int frame = -1;
  int release = -1;  ///< carry: the frame the hands let go; -1 = held to the clip's end
  PropHands hands = PropHands::both;
  PropFoot foot = PropFoot::automatic;
  bool fit = true;     ///< scale the object to the motion (else `scale`)
  double scale = 1.0;  ///< object scale when !fit
};

/// How the prop and the body agree (metres).
struct PropReport {
  double scale = 1.0;           ///< uniform scale applied to the dataset object
  double support_before = 0.0;  ///< height of what the object rests on before (0: the floor)
  double support_after = 0.0;   ///< ... after the release
  double release_jump = 0.0;    ///< how far the object moved to come to rest when let go
  /// Worst gap between a holding hand's surface and the object's while held (carry).
  double max_hand_gap = 0.0;
  /// carry, two hands: how much the hands' span varies over the hold (10th to 90th
  /// percentile); a rigid object leaves each hand up to a quarter of it off its surface.
  double span_range = 0.0;
  /// Deepest any body part goes into the object, over the clip (holding hands and forearms
  /// while they hold are not counted), and where.
  double max_penetration = 0.0;
  std::string penetration_bone;
  int penetration_frame = -1;
  double lowest_point = 0.0;  ///< lowest object point over the clip (negative: below the floor)
  double clearance = 0.0;     ///< obstacle: least gap between the body and the object
  std::vector<std::string> notes;
};

struct Prop {
  ObjectModel model;        ///< the (scaled) object, metres
  int first_frame = 0;      ///< world[0] is BVH frame first_frame
  std::vector<Pose> world;  ///< world-from-object per frame (metres, +Z up, floor z = 0)
  PropReport report;
};

/// Scripts the prop over the clip of `imp`. Errors name the frame or option that is wrong.
Result<Prop> make_prop(const replay::BvhImporter& imp, const PropRequest& req);

/// The object track CSV of `import bvh --object-track` (BVH units and axes).
std::string prop_track_csv(const replay::BvhImporter& imp, const Prop& p);
/// The prop's mesh as Wavefront OBJ in BVH units (so `import bvh` takes it with its default
/// --mesh-scale, the BVH's own scale).
std::string prop_mesh_obj(const replay::BvhImporter& imp, const Prop& p);

/// Parses "carry", "obstacle", "seat"; "both", "left", "right"; "auto", "left", "right".
Result<PropKind> parse_prop_kind(const std::string& s);
Result<PropHands> parse_prop_hands(const std::string& s);
Result<PropFoot> parse_prop_foot(const std::string& s);

}  // namespace bisector::synth
