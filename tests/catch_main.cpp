// The one Catch2 main shared by every test executable, and the per-process scratch directory
// of tests/test_tmp.h.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include "test_tmp.h"

#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>

namespace fs = std::filesystem;

namespace {
std::string g_exe = "test";

const std::string& tmp_path() {
  static const std::string p = (fs::path(BISECTOR_TEST_TMP_BASE) /
                                (g_exe + "-" + std::to_string(::getpid())))
                                   .string();
  return p;
}
}  // namespace

const char* bisector_test_tmp_dir() {
  static const bool made = [] {
    fs::create_directories(tmp_path());
    return true;
  }();
  (void)made;
  return tmp_path().c_str();
}

int main(int argc, char* argv[]) {
  if (argc > 0) g_exe = fs::path(argv[0]).filename().string();
  const int failed = Catch::Session().run(argc, argv);
  std::error_code ec;
  if (failed == 0 && fs::exists(tmp_path(), ec)) fs::remove_all(tmp_path(), ec);
  return failed;
}
