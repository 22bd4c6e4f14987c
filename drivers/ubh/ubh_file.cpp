#include "drivers/ubh/ubh_file.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>

namespace refmap::ubh {

std::optional<UbhRecording> read_ubh_file(const std::filesystem::path& path, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (error) *error = "cannot open " + path.string() + ": " + std::strerror(errno);
    return std::nullopt;
  }
  UbhParser parser;
  std::string line;
  while (std::getline(in, line)) parser.feed_line(line);
  if (in.bad()) {
    if (error) *error = "reading " + path.string() + " failed: " + std::strerror(errno);
    return std::nullopt;
  }
  return parser.finish();
}

bool looks_like_ubh(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char c = 0;
  return in.get(c) && c == '[';
}

}  // namespace refmap::ubh
