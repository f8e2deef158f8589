// write_text_file: a small file written whole or not at all.
#include <bisector/text_file.h>

#include "test_tmp.h"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using bisector::write_text_file;

namespace {
std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST_CASE("write_text_file writes and replaces; a failure leaves what was there and no temporary") {
  const std::string dir = std::string(BISECTOR_TEST_TMP) + "/text_file";
  fs::create_directories(dir);
  const std::string path = dir + "/rig.toml";
  REQUIRE(write_text_file(path, "a = 1\n").ok());
  CHECK(slurp(path) == "a = 1\n");
  REQUIRE(write_text_file(path, "a = 2\n").ok());
  CHECK(slurp(path) == "a = 2\n");
  CHECK_FALSE(fs::exists(path + ".tmp"));

  // A folder that does not exist: named, nothing created.
  const auto missing = write_text_file(dir + "/no/such/rig.toml", "x");
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().where.find("no/such/rig.toml") != std::string::npos);

  // A path that cannot be replaced (a non-empty folder is there): the folder stays, the
  // temporary is gone.
  const std::string folder = dir + "/taken";
  fs::create_directories(folder + "/inside");
  const auto taken = write_text_file(folder, "x");
  REQUIRE_FALSE(taken.ok());
  CHECK(taken.error().where == folder);
  CHECK(fs::is_directory(folder + "/inside"));
  CHECK_FALSE(fs::exists(folder + ".tmp"));
}

TEST_CASE("write_text_file on a full disk: the error says so, the old file is kept") {
  if (!fs::exists("/dev/full")) {
    WARN("skipped: no /dev/full on this machine");
    return;
  }
  const std::string dir = std::string(BISECTOR_TEST_TMP) + "/text_file_full";
  fs::create_directories(dir);
  const std::string path = dir + "/lab.toml";
  REQUIRE(write_text_file(path, "old = 1\n").ok());
  // The temporary's name leads to /dev/full, where every write fails with ENOSPC.
  fs::create_symlink("/dev/full", path + ".tmp");
  const auto st = write_text_file(path, std::string(1 << 16, 'x'));
  REQUIRE_FALSE(st.ok());
  CHECK(st.error().message.find("disk full") != std::string::npos);
  CHECK(slurp(path) == "old = 1\n");
  CHECK_FALSE(fs::exists(fs::symlink_status(path + ".tmp")));
}
