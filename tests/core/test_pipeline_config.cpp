// The pipeline config: defaults are the paper's, and bad values are named by key.
#include <bisector/pipeline_config.h>

#include <catch2/catch.hpp>

using namespace bisector;

TEST_CASE("bundled pipeline config has the paper's constants") {
  PipelineConfig c = default_pipeline_config();
  CHECK(c.feature.distance_exponent == 20.0);
  CHECK(c.feature.angle_limit_deg == 45.0);
  CHECK(c.feature.levels == 4);
  CHECK(c.feature.w1 == 0.05);
  CHECK(c.feature.w2 == 0.95);
  // The live recognizer's distance is eq. 5; the extended feature's position term is a switch.
  CHECK(c.feature.w3 == 0.0);
  auto ext = parse_pipeline_config("[feature]\nw3 = 0.02\n", "p.toml");
  REQUIRE(ext.ok());
  CHECK(ext->feature.w3 == 0.02);
  // Not the paper's 0.15: our d_multi runs smaller than the paper's, and 0.15 leaves 2-4
  // key-frames per clip where the paper shows 5-6 (Fig. 9); 0.05 gives 2-8, 4.3 on average
  // (docs/online.md).
  CHECK(c.keyframes.threshold == 0.05);
  CHECK(c.recognizer.stretch_penalty > 0.0);
}

TEST_CASE("pipeline config errors name the key") {
  auto bad_key = parse_pipeline_config("[feature]\nw4 = 1.0\n", "p.toml");
  REQUIRE_FALSE(bad_key.ok());
  CHECK(bad_key.error().to_string().find("feature.w4") != std::string::npos);
  CHECK(bad_key.error().line == 2u);

  auto bad_range = parse_pipeline_config("[feature]\nlevels = 9\n", "p.toml");
  REQUIRE_FALSE(bad_range.ok());
  CHECK(bad_range.error().message.find("feature.levels") != std::string::npos);

  auto bad_type = parse_pipeline_config("[live]\nqueue_frames = \"many\"\n", "p.toml");
  REQUIRE_FALSE(bad_type.ok());
  CHECK(bad_type.error().message.find("live.queue_frames") != std::string::npos);

  auto bad_choice = parse_pipeline_config("[feature]\nnormalisation = \"l7\"\n", "p.toml");
  REQUIRE_FALSE(bad_choice.ok());

  auto ok = parse_pipeline_config("[ibs]\ncull = false\n[keyframes]\nthreshold = 0.2\n", "p.toml");
  REQUIRE(ok.ok());
  CHECK_FALSE(ok->ibs.cull);
  CHECK(ok->keyframes.threshold == 0.2);
}

TEST_CASE("with_config_value: one key set, the others kept, the result a valid config") {
  auto fresh = with_config_value("", "lab.toml", "recognizer", "threshold_scale", 0.85);
  REQUIRE(fresh.ok());
  auto c = parse_pipeline_config(*fresh, "lab.toml");
  REQUIRE(c.ok());
  CHECK(c->recognizer.threshold_scale == 0.85);

  auto kept = with_config_value("# a lab's config\n[live]\nfeature_rate = 12\n[recognizer]\nthreshold_scale = 0.7\nsettle = 0.5\n",
                                "lab.toml", "recognizer", "threshold_scale", 1.2);
  REQUIRE(kept.ok());
  c = parse_pipeline_config(*kept, "lab.toml");
  REQUIRE(c.ok());
  CHECK(c->recognizer.threshold_scale == 1.2);
  CHECK(c->recognizer.settle == 0.5);
  CHECK(c->live.feature_rate == 12.0);

  // What would not load is refused, named.
  auto unknown = with_config_value("[recognizer]\nthreshold_scael = 1\n", "lab.toml", "recognizer", "threshold_scale", 1.0);
  REQUIRE_FALSE(unknown.ok());
  CHECK(unknown.error().message.find("threshold_scael") != std::string::npos);
  auto range = with_config_value("", "lab.toml", "recognizer", "threshold_scale", -1.0);
  REQUIRE_FALSE(range.ok());
  CHECK(range.error().message.find("recognizer.threshold_scale") != std::string::npos);
  auto not_table = with_config_value("recognizer = 3\n", "lab.toml", "recognizer", "threshold_scale", 1.0);
  REQUIRE_FALSE(not_table.ok());
  auto broken = with_config_value("[recognizer\n", "lab.toml", "recognizer", "threshold_scale", 1.0);
  REQUIRE_FALSE(broken.ok());
  CHECK(broken.error().where == "lab.toml");
}
