// `bisector --version`: the version and the data directory the binary uses. A build-tree
// binary uses $BISECTOR_DATA_DIR, then $BISECTOR_CONFIG_DIR, then the source tree's config/
// (an installed one finds its own first: tests/package/run.sh checks that).
#include <bisector/data_dir.h>
#include <bisector/version.h>

#include <cstdlib>
#include <string>

#include "cli_run.h"

using namespace bisector;
using bisector::test::run;

TEST_CASE("bisector --version prints the version and the build tree's data directory") {
  const auto r = run("--version");
  REQUIRE(r.code == 0);
  CHECK(r.out.find("bisector " + std::string(kVersion) + "\n") == 0);
  CHECK(r.out.find("(build tree)") != std::string::npos);
  CHECK(r.out.find("/config (build tree)") != std::string::npos);
}

TEST_CASE("the data directory comes from BISECTOR_DATA_DIR before BISECTOR_CONFIG_DIR") {
  const std::string dir = bisector::test::tmp_path("version_", "data");
  // run() puts the binary first; the variables go in front of it through env(1).
  const auto r = run("--version");
  REQUIRE(r.code == 0);
  const std::string cmd = "env BISECTOR_DATA_DIR=" + dir + " BISECTOR_CONFIG_DIR=/elsewhere " +
                          BISECTOR_BINARY + " --version";
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p != nullptr);
  char buf[4096];
  std::string out;
  size_t n = 0;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  REQUIRE(pclose(p) == 0);
  CHECK(out.find("data " + dir + " (BISECTOR_DATA_DIR)") != std::string::npos);
}

TEST_CASE("this test binary, inside the build tree, finds the source tree's data") {
  if (std::getenv("BISECTOR_DATA_DIR") || std::getenv("BISECTOR_CONFIG_DIR")) return;
  const DataDir d = find_data_dir();
  CHECK(d.origin == "build tree");
  CHECK(self_binary_path().find("apps_tests") != std::string::npos);
}
