#include "util/files.h"

#include <cctype>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace asperity {

void write_file_atomically(const std::string& path, const std::string& contents) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path tmp = target.parent_path() / ("." + target.filename().string() + ".tmp");
  {
    std::ofstream out(tmp, std::ios::binary);
    out << contents;
    if (!out) throw std::runtime_error(tmp.string() + ": cannot write");
  }
  fs::rename(tmp, target);
}

std::string safe_file_stem(const std::string& path) {
  std::string stem;
  for (char c : std::filesystem::path(path).stem().string())
    stem += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
  return stem;
}

}  // namespace asperity
