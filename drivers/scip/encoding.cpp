#include "drivers/scip/encoding.hpp"

namespace refmap::scip {

void append_encoded(std::string& out, std::uint32_t value, int width) {
  for (int shift = 6 * (width - 1); shift >= 0; shift -= 6) {
    out.push_back(static_cast<char>(((value >> shift) & 0x3f) + kEncodingOffset));
  }
}

std::string encode_value(std::uint32_t value, int width) {
  std::string out;
  append_encoded(out, value, width);
  return out;
}

}  // namespace refmap::scip
