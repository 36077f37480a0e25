// Files appear complete or not at all: written to a temporary name in the same folder and
// renamed into place (a crash or interrupt leaves the previous file intact).
#pragma once

#include <string>

namespace asperity {

void write_file_atomically(const std::string& path, const std::string& contents);

// A path's stem with everything but letters, digits, '-' and '_' turned into '_': the name
// every export derives its files from.
std::string safe_file_stem(const std::string& path);

}  // namespace asperity
