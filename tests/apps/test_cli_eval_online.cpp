// `bisector eval-online` through the real binary, end to end: synthetic clips indexed, two
// continuous sessions of two subjects replayed through the live pipeline, and the studies on
// their kept features (--sweep, --calibrate-by-subject, --explain), with summary.json and
// events.jsonl as JSON. A whole-dataset check (labelled slow: the normal build runs it).
#include <bisector/pipeline_config.h>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <cmath>
#include <map>
#include <regex>

#include "cli_run.h"

using bisector::test::Run;
using bisector::test::run;
using bisector::test::slurp;
using bisector::test::tmp_path;
namespace fs = std::filesystem;

namespace {
// "segments: ... TP" is not printed; the per-session lines are: sum their TP/FP/FN.
std::array<int, 3> session_totals(const std::string& out) {
  std::array<int, 3> t{0, 0, 0};
  const std::regex re(R"(TP (\d+) FP (\d+) FN (\d+), right at half-way)");
  for (auto it = std::sregex_iterator(out.begin(), out.end(), re); it != std::sregex_iterator(); ++it)
    for (int k = 0; k < 3; ++k) t[size_t(k)] += std::stoi((*it)[k + 1]);
  return t;
}
}  // namespace

TEST_CASE("bisector eval-online: a live replay per session, then the sweep, calibration and explain") {
  const std::string dir = tmp_path("cli_eval_online", "");
  fs::remove_all(dir);
  fs::create_directories(dir);
  REQUIRE(run("synth --out " + dir + "/clips --clips 30 --rate 30 --seed 5").code == 0);
  REQUIRE(run("synth --continuous --out " + dir + "/cont --sessions 2 --interactions 3 --object large_bin "
              "--rate 60 --seed 7").code == 0);
  Run r = run("index " + dir + "/clips -o " + dir + "/db.db --rate 5 --methods multi_pfh");
  INFO(r.out);
  REQUIRE(r.code == 0);

  const std::string base = "eval-online --db " + dir + "/db.db " + dir + "/cont --feature-rate 5";
  r = run(base + " --calibrate-by-subject");
  CHECK(r.code != 0);
  CHECK_THAT(r.out, Catch::Contains("--calibrate-by-subject needs the candidate scales as --sweep"));

  r = run(base + " --write-config " + dir + "/lab.toml");
  CHECK(r.code != 0);
  CHECK_THAT(r.out, Catch::Contains("--write-config writes the scale --calibrate-by-subject chooses"));

  r = run(base + " --sweep 0.85 2 --calibrate-by-subject --explain --out " + dir + "/out --write-config " + dir +
          "/lab.toml");
  INFO(r.out);
  REQUIRE(r.code == 0);
  const auto live = session_totals(r.out);
  // The sweep re-runs the recognizer on the kept features: at the default scale (0.85) it finds
  // exactly what the live runs found.
  std::smatch m;
  REQUIRE(std::regex_search(r.out, m, std::regex(R"(\n\s*[0-9.]+\s+[0-9.]+\s+0\.850\s+(\d+)\s+(\d+)\s+(\d+))")));
  CHECK(std::stoi(m[1]) == live[0]);
  CHECK(std::stoi(m[2]) == live[1]);
  CHECK(std::stoi(m[3]) == live[2]);
  CHECK(std::regex_search(r.out, std::regex(R"(\n\s*[0-9.]+\s+[0-9.]+\s+2\.000\s+\d+)")));
  // Calibration: a row per subject of the two sessions, then the pooled held-out score.
  CHECK(std::regex_search(r.out, std::regex(R"(\nC01\s+[0-9.]+ )")));
  CHECK(std::regex_search(r.out, std::regex(R"(\nC02\s+[0-9.]+ )")));
  CHECK_THAT(r.out, Catch::Contains("held-out subjects pooled"));
  // The scale best over every subject, written to a config that loads with it.
  REQUIRE(std::regex_search(r.out, m, std::regex(R"(over every subject: scale ([0-9.]+),)")));
  const double chosen = std::stod(m[1]);
  std::map<std::string, double> f1;  // the sweep's F1 per scale (printed to 3 decimals)
  const std::regex row(R"(\n\s*[0-9.]+\s+[0-9.]+\s+(0\.850|2\.000)\s+\d+\s+\d+\s+\d+\s+[0-9.]+\s+[0-9.]+\s+([0-9.]+))");
  for (auto it = std::sregex_iterator(r.out.begin(), r.out.end(), row); it != std::sregex_iterator(); ++it)
    f1[(*it)[1]] = std::stod((*it)[2]);
  REQUIRE(f1.size() == 2);
  if (std::abs(f1["2.000"] - f1["0.850"]) > 0.0015) CHECK(chosen == (f1["2.000"] > f1["0.850"] ? 2.0 : 0.85));
  else CHECK((chosen == 0.85 || chosen == 2.0));
  const auto lab = bisector::load_pipeline_config(dir + "/lab.toml");
  REQUIRE(lab.ok());
  CHECK(lab->recognizer.threshold_scale == chosen);
  // The bundled default's other values are in it (the file is complete, not a fragment).
  const bisector::PipelineConfig def = bisector::default_pipeline_config();
  CHECK(lab->ibs.shell_radius_factor == def.ibs.shell_radius_factor);
  CHECK(lab->keyframes.threshold == def.keyframes.threshold);
  CHECK(lab->recognizer.stretch_penalty == def.recognizer.stretch_penalty);
  CHECK_THAT(slurp(dir + "/lab.toml"), Catch::Contains("shell_radius_factor"));
  CHECK_THAT(slurp(dir + "/lab.toml"), Catch::StartsWith("# bisector eval-online --calibrate-by-subject"));
  // Explain: every true segment, with each class's distance against its threshold.
  CHECK_THAT(r.out, Catch::Contains("continuous_0.bsn:") && Catch::Contains("continuous_1.bsn:"));
  CHECK(std::regex_search(r.out, std::regex(R"(pick_up=[0-9.]+/)")));

  const auto summary = nlohmann::json::parse(slurp(dir + "/out/summary.json"));
  CHECK(summary["sessions"] == 2);
  CHECK(summary["tp"] == live[0]);
  CHECK(summary["fp"] == live[1]);
  CHECK(summary["fn"] == live[2]);
  std::ifstream ev(dir + "/out/events.jsonl");
  int lines = 0;
  for (std::string l; std::getline(ev, l); ++lines) {
    const auto j = nlohmann::json::parse(l);
    CHECK_THAT(j["session"].get<std::string>(), Catch::EndsWith(".bsn"));
    CHECK(j["event"].contains("type"));
  }
  CHECK(lines >= live[0] + live[1]);  // every event, and the provisional label's changes
}
