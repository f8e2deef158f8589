// Small text files written whole or not at all (text_file.h).
#include <bisector/text_file.h>

#include <cstdio>
#include <fstream>

namespace bisector {

Status write_text_file(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return Error{"cannot create", tmp, {}, {}};
    f.write(text.data(), static_cast<std::streamsize>(text.size()));
    f.flush();
    if (!f) {
      f.close();
      std::remove(tmp.c_str());
      return Error{"cannot write (disk full?)", tmp, {}, {}};
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return Error{"cannot replace", path, {}, {}};
  }
  return {};
}

}  // namespace bisector
