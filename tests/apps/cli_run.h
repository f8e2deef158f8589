// Running the real `bisector` binary from a test: its exit code and everything it printed.
#pragma once

#include <sys/wait.h>
#include <catch2/catch.hpp>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include "test_tmp.h"

namespace bisector::test {

struct Run {
  int code = -1;
  std::string out;  // stdout and stderr
};

/// `bisector ARGS` through the shell (ARGS is shell text: quote what needs it).
inline Run run(const std::string& args) {
  const std::string cmd = std::string(BISECTOR_BINARY) + " " + args + " 2>&1";
  Run r;
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p != nullptr);
  std::array<char, 4096> buf{};
  size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

/// A path in the tests' scratch directory, `prefix` + `name`.
inline std::string tmp_path(const std::string& prefix, const std::string& name) {
  std::filesystem::create_directories(BISECTOR_TEST_TMP);
  return std::string(BISECTOR_TEST_TMP) + "/" + prefix + name;
}

inline std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

}  // namespace bisector::test
