// SCIP 2.0 character encoding (protocol spec section 2.10): each character carries 6 bits
// (char - 0x30), most significant first; check character = low 6 bits of the byte sum + 0x30.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace refmap::scip {

inline constexpr char kEncodingOffset = 0x30;
inline constexpr char kMaxEncodedChar = 0x30 + 0x3f;  // 'o'

// Decodes 2, 3 or 4 encoded characters; nullopt if a character is outside '0'..'o'.
inline std::optional<std::uint32_t> decode_value(std::string_view chars) {
  std::uint32_t value = 0;
  for (char c : chars) {
    if (c < kEncodingOffset || c > kMaxEncodedChar) return std::nullopt;
    value = (value << 6) | static_cast<std::uint32_t>(c - kEncodingOffset);
  }
  return value;
}

// Appends `value` encoded in `width` characters (the value is truncated to 6*width bits).
void append_encoded(std::string& out, std::uint32_t value, int width);
std::string encode_value(std::uint32_t value, int width);

// The check character of a line's payload (spec example: "ABC012" -> 'I').
inline char check_character(std::string_view payload) {
  unsigned sum = 0;
  for (char c : payload) sum += static_cast<unsigned char>(c);
  return static_cast<char>((sum & 0x3f) + kEncodingOffset);
}

// A line of payload followed by its check character.
inline bool has_valid_check(std::string_view line_with_check) {
  if (line_with_check.empty()) return false;
  return check_character(line_with_check.substr(0, line_with_check.size() - 1)) ==
         line_with_check.back();
}

}  // namespace refmap::scip
