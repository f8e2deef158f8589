// Object plausibility checks (pipeline/plausibility.h): a box in the right units passes; the
// same mesh at the wrong scale (metres read as BVH units, or BVH units read as metres: a 5 m
// box with the body inside it) is warned about, with the scale it assumed.
#include <bisector/pipeline/plausibility.h>
#include <bisector/synth/generator.h>

#include <catch2/catch.hpp>

using namespace bisector;

namespace {
bool has(const std::vector<std::string>& ws, const std::string& part) {
  for (const auto& w : ws)
    if (w.find(part) != std::string::npos) return true;
  return false;
}
}  // namespace

TEST_CASE("object plausibility: the right scale passes, wrong scales are named") {
  synth::ClipSpec spec;
  for (const auto& sp : synth::default_dataset_specs(1, 185, 30.0))
    if (sp.object == "box") {
      spec = sp;
      break;
    }
  REQUIRE(spec.object == "box");
  const replay::Session s = synth::generate_clip(spec);
  REQUIRE(s.rig.object.has_value());
  RigConfig rig = s.rig;

  auto ok = pipeline::check_object_plausibility(rig, s.samples);
  INFO((ok.ok() ? "" : ok.error().to_string()));
  REQUIRE(ok.ok());
  CHECK(ok->warnings.empty());
  CHECK(ok->size == Approx(0.40).margin(0.01));  // the box's longest side
  CHECK(ok->frames > 10);
  CHECK(ok->body_inside == 0.0);

  SECTION("a mesh in BVH units read as metres: huge, with the body inside") {
    rig.object->mesh_scale = 1.0 / 0.056444;  // CMU units per metre
    auto w = pipeline::check_object_plausibility(rig, s.samples);
    REQUIRE(w.ok());
    CHECK(w->size > pipeline::kMaxObjectSize);
    CHECK(has(w->warnings, "larger than 3 m"));
    CHECK(has(w->warnings, "--mesh-scale 1"));
    CHECK(w->body_inside > pipeline::kMaxInsideFraction);
    CHECK(has(w->warnings, "pelvis is inside"));
  }
  SECTION("a mesh in metres read as BVH units: tiny") {
    rig.object->mesh_scale = 0.056444;
    auto w = pipeline::check_object_plausibility(rig, s.samples);
    REQUIRE(w.ok());
    CHECK(w->size < pipeline::kMinObjectSize);
    CHECK(has(w->warnings, "smaller than"));
    CHECK(has(w->warnings, "0.056444 m per mesh unit"));
  }
  SECTION("no object is an error") {
    rig.object.reset();
    CHECK_FALSE(pipeline::check_object_plausibility(rig, s.samples).ok());
  }
}
