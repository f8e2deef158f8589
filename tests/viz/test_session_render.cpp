// The session preview: a small session made in code (the rest pose, the default rig's object
// beside the right hand) draws panels that are not blank, through the pipeline's frame
// assembly and mesh loading.
#include <bisector/viz/canvas.h>
#include <bisector/viz/session_render.h>

#include "../pipeline/feature_test_support.h"

#include <catch2/catch.hpp>

#include <filesystem>
#include "test_tmp.h"

using namespace bisector;

namespace {

// 30 frames at 30 Hz: the body standing, its right hand moving 1 cm a frame, the object still.
replay::Session standing_session() {
  replay::Session s;
  s.format_version = replay::kSessionFormatVersion;
  s.rig = default_rig();
  s.metadata.object = "box";
  s.metadata.sample_rate = 30;
  RigFrame f = test::rest_frame(s.rig);
  const Pose object{test::bone_tip(s.rig, f, Bone::right_hand) + Eigen::Vector3d(0.25, 0, 0),
                    Eigen::Quaterniond::Identity()};
  for (int n = 0; n < 30; ++n) {
    const double t = 100.0 + n / 30.0;
    f.bone(Bone::right_hand).position.x() += 0.01;
    auto add = [&](uint16_t id, const Pose& p) {
      SensorSample smp;
      smp.sensor_id = id;
      smp.frame_no = static_cast<uint64_t>(n);
      smp.device_time = smp.host_time = t;
      smp.position = p.position;
      smp.orientation = p.orientation;
      s.samples.push_back(smp);
    };
    for (int b = 0; b < kBoneCount; ++b)
      if (const auto& spec = s.rig.bones[b]; spec.sensor)
        add(*spec.sensor, sensor_pose_for(f.bones[b], spec.sensor_in_bone));
    if (s.rig.object)
      for (const auto& os : s.rig.object->sensors)
        add(os.id, sensor_pose_for(object, os.sensor_in_object));
  }
  s.annotations.push_back({1, 100.2, 100.8, "hold", "box"});
  return s;
}

}  // namespace

TEST_CASE("a session renders to panels that are not blank", "[viz][render]") {
  const replay::Session s = standing_session();
  const std::string png = std::string(BISECTOR_TEST_TMP) + "/viz_session.png";
  std::filesystem::create_directories(BISECTOR_TEST_TMP);
  viz::RenderOptions ro;
  ro.frames = 3;
  ro.panel_px = 120;
  if (!viz::drawing_available().ok()) {
    CHECK_THROWS_WITH(viz::render_session_png(s, png, ro),
                      Catch::Contains("BISECTOR_WITH_CAIRO=OFF"));
    return;
  }
  viz::render_session_png(s, png, ro);
  auto img = viz::read_png(png);
  REQUIRE(img.ok());
  CHECK(img->width == 360);
  CHECK(img->height == 120);
  // Each panel holds the body (blue-grey capsules) and the object (orange triangles).
  for (int k = 0; k < 3; ++k) {
    size_t body = 0, object = 0;
    for (int y = 30; y < 120; ++y)
      for (int x = k * 120; x < (k + 1) * 120 - 2; ++x) {
        const viz::Rgba8 p = img->at(x, y);
        body += p.b > p.r + 40;
        object += p.r > p.b + 60;
      }
    CHECK(body > 100);
    CHECK(object > 10);
  }
}

TEST_CASE("a session without samples is not drawn", "[viz][render]") {
  replay::Session s;
  s.rig = default_rig();
  CHECK_THROWS_WITH(viz::render_session_png(s, std::string(BISECTOR_TEST_TMP) + "/none.png", {}),
                    Catch::Contains(viz::drawing_available().ok() ? "no samples" : "Cairo"));
}
