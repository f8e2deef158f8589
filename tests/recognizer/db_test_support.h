// The databases a database test runs against: always a fresh SQLite file, and a fresh
// PostgreSQL database when BISECTOR_TEST_PG names a server (scripts/test.sh starts a
// throw-away one with scripts/pg-test-server.sh; without it the PostgreSQL runs are skipped,
// and say so).
#pragma once

#include <bisector/pipeline/feature.h>

#include <catch2/catch.hpp>

#include <unistd.h>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>
#include "test_tmp.h"

namespace bisector::test {

/// A valid feature with every value v (V^r all v, the PFH v/125).
inline pipeline::FrameFeature uniform_feature(float v) {
  pipeline::FrameFeature f;
  f.valid = true;
  f.time = v;
  for (int r = 0; r < pipeline::kLevelCount; ++r) f.V[r].assign(pipeline::kLevelSizes[r], v);
  f.pfh.fill(v / 125.0f);
  return f;
}

inline std::string fresh_sqlite(const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path p = fs::path(BISECTOR_TEST_TMP) / name;
  fs::create_directories(p.parent_path());
  for (const char* ext : {"", "-wal", "-shm", "-spill.db"}) fs::remove(p.string() + ext);
  return p.string();
}

/// The server's URI with another database name.
inline std::string pg_uri_for(const std::string& server, const std::string& dbname) {
  const auto slash = server.find('/', server.find("://") + 3);
  const auto query = server.find('?');
  const std::string base = server.substr(0, slash == std::string::npos ? query : slash);
  return base + "/" + dbname + (query == std::string::npos ? "" : server.substr(query));
}

/// A new, empty database on the test server (nullopt, with a note, if there is none).
inline std::optional<std::string> fresh_pg(const std::string& name) {
  const char* server = std::getenv("BISECTOR_TEST_PG");
  if (!server || !*server) {
    WARN("PostgreSQL run skipped: BISECTOR_TEST_PG is not set (scripts/test.sh sets it)");
    return std::nullopt;
  }
  static std::atomic<int> n{0};
  std::string db = "t_";
  for (char c : name) db += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  db += "_" + std::to_string(getpid()) + "_" + std::to_string(n++);
  const std::string cmd = "createdb --maintenance-db='" + pg_uri_for(server, "postgres") + "' " + db;
  REQUIRE(std::system(cmd.c_str()) == 0);
  return pg_uri_for(server, db);
}

inline std::vector<std::string> fresh_targets(const std::string& name) {
  std::vector<std::string> t{fresh_sqlite(name + ".db")};
  if (auto pg = fresh_pg(name)) t.push_back(*pg);
  return t;
}

}  // namespace bisector::test
