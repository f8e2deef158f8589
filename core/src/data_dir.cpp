// find_data_dir(): the bundled data next to the installed binary, from the environment, or
// (build tree only) from the source tree. See data_dir.h for the order and why.
#include <bisector/data_dir.h>
#include <bisector/rig.h>

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <system_error>

#ifndef BISECTOR_SOURCE_DATA_DIR
#define BISECTOR_SOURCE_DATA_DIR ""
#endif
#ifndef BISECTOR_BUILD_DIR
#define BISECTOR_BUILD_DIR ""
#endif

namespace bisector {
namespace fs = std::filesystem;

namespace {

bool has_data(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / "pipeline" / "default.toml", ec);
}

fs::path canonical_or_self(const fs::path& p) {
  std::error_code ec;
  fs::path c = fs::weakly_canonical(p, ec);
  return ec ? p : c;
}

// True if `p` lies inside directory `dir` (both canonical).
bool inside(const fs::path& p, const fs::path& dir) {
  if (dir.empty()) return false;
  auto pi = p.begin();
  for (auto di = dir.begin(); di != dir.end(); ++di, ++pi) {
    if (di->empty()) continue;  // a trailing separator
    if (pi == p.end() || *pi != *di) return false;
  }
  return true;
}

}  // namespace

std::string self_binary_path() {
  // dladdr names the shared object holding this function; for the main executable glibc
  // gives argv[0] or nothing, so /proc/self/exe stands in for it.
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&self_binary_path), &info) != 0 && info.dli_fname &&
      *info.dli_fname) {
    const fs::path p = info.dli_fname;
    if (p.is_absolute() && p.filename().string().find(".so") != std::string::npos)
      return canonical_or_self(p).string();
  }
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : exe.string();
}

DataDir find_data_dir() {
  const fs::path self = self_binary_path();
  fs::path first;
  if (!self.empty()) {
    const fs::path dir = self.parent_path();
    for (const fs::path& c :
         {dir / ".." / "share" / "bisector", dir / ".." / ".." / ".." / "share" / "bisector"}) {
      if (first.empty()) first = c.lexically_normal();
      if (has_data(c)) return {canonical_or_self(c).string(), "installed"};
    }
  }
  for (const char* name : {"BISECTOR_DATA_DIR", "BISECTOR_CONFIG_DIR"})
    if (const char* env = std::getenv(name); env && *env) return {env, name};
  const fs::path build = std::string(BISECTOR_BUILD_DIR);
  if (!self.empty() && !build.empty() &&
      inside(canonical_or_self(self), canonical_or_self(build)) &&
      has_data(BISECTOR_SOURCE_DATA_DIR))
    return {BISECTOR_SOURCE_DATA_DIR, "build tree"};
  return {first.string(), "none"};
}

std::string config_dir() { return find_data_dir().path; }

}  // namespace bisector
