// The one table of source kinds (live/sources.h): replay specs, bare session paths, every
// driver kind, unknown kinds refused with the known ones listed.
#include <bisector/drivers/open.h>
#include <bisector/live/sources.h>
#include <bisector/replay/replay_source.h>
#include <bisector/replay/session.h>
#include <bisector/rig.h>

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "test_tmp.h"

using namespace bisector;
using namespace std::chrono_literals;

namespace {

/// A session of `frames` frames of 16 sensors at 240 Hz with `rig`, written to `path`; its
/// sample count.
size_t write_session(const std::string& path, int frames, const RigConfig& rig = default_rig()) {
  replay::SessionMetadata md;
  md.sample_rate = 240.0;
  std::vector<SensorSample> samples;
  for (int f = 0; f < frames; ++f)
    for (uint16_t id = 0; id < 16; ++id) {
      SensorSample x;
      x.sensor_id = id;
      x.frame_no = uint64_t(f);
      x.host_time = 10.0 + f / 240.0;
      x.device_time = f / 240.0;
      samples.push_back(x);
    }
  replay::SessionWriter w(path, md, rig);
  w.write(samples);
  return samples.size();
}

/// Samples delivered until the source ends.
size_t count_samples(drivers::Source& src) {
  size_t n = 0;
  drivers::SampleBatch b;
  for (;;) {
    b.clear();
    const auto st = src.read(b, 2000ms);
    n += b.samples.size();
    if (st == drivers::ReadStatus::end) return n;
  }
}

}  // namespace

TEST_CASE("open_source opens replay specs and bare session paths, and rejects unknown kinds") {
  const std::string path = std::string(BISECTOR_TEST_TMP) + "/sources_open.bsn";
  const size_t n = write_session(path, 48);
  auto src = live::open_source("replay:" + path + "?factor=0");
  REQUIRE(src.ok());
  CHECK((*src)->rig().has_value());
  CHECK(count_samples(**src) == n);
  // The second half: start at 0.1 s of a 0.2 s recording.
  auto bare = live::open_source(path + "?factor=0&start=0.1");
  REQUIRE(bare.ok());
  CHECK(count_samples(**bare) == n / 2);
  auto bad = live::open_source("teleport:/dev/null");
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().to_string(), Catch::Contains("unknown source") && Catch::Contains("replay:"));
  CHECK_THAT(bad.error().to_string(), Catch::Contains("teleport:/dev/null"));
  CHECK_FALSE(live::open_source(path + ".missing").ok());
}

TEST_CASE("the source table is replay's row then every driver kind, each in --help") {
  const auto& kinds = live::source_kinds();
  const auto& drivers = drivers::driver_source_kinds();
  REQUIRE(kinds.size() == drivers.size() + 1);
  CHECK(kinds[0].prefix == "replay:");
  const std::string usage = live::source_usage();
  for (size_t i = 0; i < drivers.size(); ++i) {
    INFO(drivers[i].prefix);
    CHECK(kinds[i + 1].prefix == drivers[i].prefix);
    CHECK(kinds[i + 1].open == drivers[i].open);
    CHECK(usage.find(drivers[i].usage) != std::string::npos);
  }
}

TEST_CASE("the rig of a run: the file given, else the source's own") {
  const std::string path = std::string(BISECTOR_TEST_TMP) + "/sources_rig.bsn";
  RigConfig short_rig = default_rig();
  short_rig.bones[0].length *= 0.8;
  write_session(path, 4, short_rig);
  auto src = live::open_source("replay:" + path + "?factor=0");
  REQUIRE(src.ok());
  CHECK(live::rig_for("", **src).bones[0].length == Approx(short_rig.bones[0].length));
  RigConfig tall = default_rig();
  tall.bones[0].length *= 1.25;
  const std::string rig_path = std::string(BISECTOR_TEST_TMP) + "/tall.toml";
  std::ofstream(rig_path) << rig_to_toml(tall);
  CHECK(live::rig_for(rig_path, **src).bones[0].length == Approx(tall.bones[0].length));
  CHECK_THROWS_WITH(live::rig_for(rig_path + ".missing", **src), Catch::Contains("tall.toml.missing"));
}
