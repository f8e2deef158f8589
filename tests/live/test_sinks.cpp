// The live pipeline's JSON output: every line one JSON object, labels escaped whatever they
// hold, values not representable in JSON (NaN) written as null, never as bare text.
#include <bisector/live/sinks.h>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <limits>

#include "test_tmp.h"

using namespace bisector;
using Json = nlohmann::json;

namespace {

recognizer::InteractionEvent event(const std::string& label) {
  recognizer::InteractionEvent e;
  e.label = label;
  e.object = "box";
  e.start_time = 1.23456789;
  e.end_time = 2.5;
  e.emitted_at = 3.0;
  e.distance = 0.0042;
  e.score = 0.812345;
  e.best_clip = 17;
  e.start_frame = 30;
  e.end_frame = 60;
  return e;
}

}  // namespace

TEST_CASE("an event's JSON escapes its label and rounds its times") {
  const std::string label = "pick \"up\" \\ \n\t é";
  const Json j = Json::parse(live::event_json(event(label)));
  CHECK(j["type"] == "interaction");
  CHECK(j["label"] == label);
  CHECK(j["object"] == "box");
  CHECK(j["start"].get<double>() == 1.2346);
  CHECK(j["score"].get<double>() == 0.8123);
  CHECK(j["best_clip"] == 17);
  CHECK(j["end_frame"] == 60);
  auto nan = event("x");
  nan.distance = std::numeric_limits<double>::quiet_NaN();
  CHECK(Json::parse(live::event_json(nan))["distance"].is_null());
  // Bytes that are not UTF-8 are replaced, not written through.
  CHECK_NOTHROW(Json::parse(live::event_json(event(std::string("bad \xff\xfe byte")))));
}

TEST_CASE("a provisional label's JSON: null when nothing is under the limit") {
  recognizer::ProvisionalLabel p{4.5, "", 1.7, 0};
  const Json none = Json::parse(live::provisional_json(p));
  CHECK(none["type"] == "provisional");
  CHECK(none["label"].is_null());
  p.label = "step_over";
  CHECK(Json::parse(live::provisional_json(p))["label"] == "step_over");
}

TEST_CASE("the JSON-lines sink writes one object per line: events, provisional labels, features, summary") {
  const std::string path = std::string(BISECTOR_TEST_TMP) + "/sink.jsonl";
  {
    live::JsonLinesSink sink(path, true);
    sink.on_event(event("a\"b"));
    sink.on_provisional({1.0, "a\"b", 0.5, 3});
    pipeline::FrameFeature f;
    f.time = 0.25;
    f.frame_no = 7;
    f.valid = true;
    sink.on_feature(f);
    live::LiveCounters c;
    c.samples = 100;
    c.events = 1;
    c.stream_seconds = 1.5;
    sink.close(c);
  }
  std::ifstream in(path);
  std::vector<Json> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(Json::parse(l));
  REQUIRE(lines.size() == 4);
  CHECK(lines[0]["label"] == "a\"b");
  CHECK(lines[1]["type"] == "provisional");
  CHECK(lines[2]["type"] == "feature");
  CHECK(lines[2]["frame"] == 7);
  CHECK(lines[2]["valid"] == true);
  CHECK(lines[3]["type"] == "summary");
  CHECK(lines[3]["samples"] == 100);
  CHECK(lines[3]["stream_seconds"].get<double>() == 1.5);
  CHECK_THROWS_AS(live::JsonLinesSink("/nonexistent-dir/x.jsonl"), BisectorError);
}
