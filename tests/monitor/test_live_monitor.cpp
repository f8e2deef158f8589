// The live monitor sink on a real socket: what the page is told about each part's sensor and
// each class's best candidate.
#include <bisector/monitor/client.h>
#include <bisector/monitor/frames.h>
#include <bisector/monitor/live_monitor.h>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <limits>
#include <thread>
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::monitor;
using nlohmann::json;

namespace {

/// The next message of `type` (JSON) the client gets within `seconds`.
std::optional<json> next_json(Client& c, const std::string& type, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    auto m = c.read(0.2);
    if (!m || m->binary) continue;
    json j = json::parse(m->data);
    if (j.value("type", "") == type) return j;
  }
  return std::nullopt;
}

std::optional<PosesFrame> next_poses(Client& c, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    auto m = c.read(0.2);
    if (!m || !m->binary) continue;
    auto d = decode_binary(m->data);
    REQUIRE(d.ok());
    if (const auto* p = std::get_if<PosesFrame>(&*d)) return *p;
  }
  return std::nullopt;
}

}  // namespace

TEST_CASE("part status: a part's validity and what its sensor reported") {
  CHECK(part_status(true, SensorStatus::ok) == PartStatus::ok);
  CHECK(part_status(true, SensorStatus::distorted) == PartStatus::distorted);
  for (auto r : {SensorStatus::missing, SensorStatus::out_of_range, SensorStatus::invalid})
    CHECK(part_status(true, r) == PartStatus::held);
  CHECK(part_status(false, SensorStatus::missing) == PartStatus::missing);
  CHECK(part_status(false, SensorStatus::out_of_range) == PartStatus::out_of_range);
  CHECK(part_status(false, SensorStatus::invalid) == PartStatus::invalid);
  for (int s = 0; s <= static_cast<int>(kLastPartStatus); ++s)
    CHECK(part_status_name(static_cast<PartStatus>(s)) != "unknown");
}

TEST_CASE("the live monitor tells the page each part's sensor state and every class's candidate") {
  LiveMonitorOptions mo;
  mo.ibs_rate = 0;       // no IBS thread: poses and ticks only
  mo.pose_rate = 1000;   // every frame published
  mo.source = "test";
  ServerOptions so;
  const std::filesystem::path web = std::filesystem::path(BISECTOR_TEST_TMP) / "live-monitor-web";
  std::filesystem::create_directories(web);
  std::ofstream(web / "index.html") << "<!doctype html><title>t</title>";
  so.web_dir = web.string();
  LiveMonitor mon(std::move(so), default_rig(), mo);
  Client c({"127.0.0.1", mon.server().port(), "/ws", {}});
  REQUIRE(next_json(c, "hello", 5.0));
  for (int i = 0; i < 100 && mon.server().clients() == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  REQUIRE(mon.server().clients() == 1);

  RigFrame f;
  f.time = 3.0;
  f.frame_no = 720;
  f.bone_valid.fill(true);
  f.object_valid = true;
  const int head = static_cast<int>(Bone::head), lhand = static_cast<int>(Bone::left_hand),
            rfoot = static_cast<int>(Bone::right_foot);
  f.part_status[head] = SensorStatus::distorted;
  f.part_status[lhand] = SensorStatus::missing;  // valid: its last pose held
  f.part_status[rfoot] = SensorStatus::out_of_range;
  f.bone_valid[rfoot] = false;
  f.part_status[kBoneCount] = SensorStatus::invalid;
  f.object_valid = false;
  mon.on_frame(f);
  const auto poses = next_poses(c, 5.0);
  REQUIRE(poses);
  CHECK(poses->parts[head].status == PartStatus::distorted);
  CHECK(poses->parts[lhand].status == PartStatus::held);
  CHECK(poses->parts[rfoot].status == PartStatus::out_of_range);
  CHECK(poses->parts[kBoneCount].status == PartStatus::invalid);
  CHECK(poses->parts[static_cast<int>(Bone::torso)].status == PartStatus::ok);

  live::Tick t;
  t.stream_time = 3.0;
  t.candidate = recognizer::Candidate{"pick_up", 0.4, 17, 0.05};
  t.classes = {{"pick_up", 0.4, 17, 0.05},
               {"put_down", 1.7, 21, 0.04},
               {"step_over", std::numeric_limits<double>::infinity(), 0, 0.06}};
  mon.on_tick(t);
  const auto tick = next_json(c, "tick", 5.0);
  REQUIRE(tick);
  const json& parts = (*tick)["parts"];
  REQUIRE(parts.size() == 15);
  CHECK(parts[head] == "distorted");
  CHECK(parts[lhand] == "held");
  CHECK(parts[rfoot] == "out_of_range");
  CHECK(parts[kBoneCount] == "invalid");
  CHECK(parts[static_cast<int>(Bone::torso)] == "ok");
  const json& classes = (*tick)["classes"];
  REQUIRE(classes.size() == 3);
  CHECK(classes[0]["label"] == "pick_up");
  CHECK(classes[0]["score"].get<double>() == Approx(0.4));
  CHECK(classes[0]["distance"].get<double>() == Approx(0.02));
  CHECK(classes[0]["threshold"].get<double>() == Approx(0.05));
  CHECK(classes[0]["clip"] == 17);
  CHECK(classes[1]["score"].get<double>() == Approx(1.7));
  CHECK(classes[2]["label"] == "step_over");
  CHECK(classes[2]["score"].is_null());  // no alignment yet: null, not a number
  CHECK(classes[2]["distance"].is_null());
  CHECK(classes[2]["threshold"].get<double>() == Approx(0.06));
  CHECK((*tick)["candidate"]["label"] == "pick_up");
}
