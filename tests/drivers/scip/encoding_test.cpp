#include "drivers/scip/encoding.hpp"

#include <gtest/gtest.h>

namespace refmap::scip {
namespace {

// The examples of the SCIP 2.0 specification (C-42-03320B, section 2.10 / notes/scip.md).
TEST(Encoding, DecodesSpecificationExamples) {
  EXPECT_EQ(decode_value("CB"), 1234u);
  EXPECT_EQ(decode_value("1Dh"), 5432u);
  EXPECT_EQ(decode_value("m2@0"), 16000000u);
}

TEST(Encoding, EncodesSpecificationExamples) {
  EXPECT_EQ(encode_value(1234, 2), "CB");
  EXPECT_EQ(encode_value(5432, 3), "1Dh");
  EXPECT_EQ(encode_value(16000000, 4), "m2@0");
}

TEST(Encoding, RoundTripsTheWholeRangeOfEachWidth) {
  for (int width = 2; width <= 4; ++width) {
    const std::uint32_t max = (1u << (6 * width)) - 1;
    for (std::uint32_t v : {0u, 1u, 63u, 64u, max / 2, max - 1, max}) {
      EXPECT_EQ(decode_value(encode_value(v, width)), v) << "width " << width;
    }
  }
}

TEST(Encoding, RejectsCharactersOutsideTheAlphabet) {
  EXPECT_FALSE(decode_value("/0"));  // 0x2f is below '0'
  EXPECT_FALSE(decode_value("0p"));  // 'p' = 0x70 is above 'o'
  EXPECT_FALSE(decode_value("0&0"));
}

TEST(Encoding, CheckCharacterOfSpecificationExample) {
  EXPECT_EQ(check_character("ABC012"), 'I');
  EXPECT_TRUE(has_valid_check("ABC012I"));
  EXPECT_FALSE(has_valid_check("ABC012J"));
}

TEST(Encoding, StatusCheckCharactersFromTheNotes) {
  EXPECT_EQ(check_character("00"), 'P');
  EXPECT_EQ(check_character("99"), 'b');
  EXPECT_EQ(check_character("01"), 'Q');
  EXPECT_EQ(check_character("02"), 'R');
  EXPECT_EQ(check_character("04"), 'T');
  EXPECT_EQ(check_character("0E"), 'e');
}

}  // namespace
}  // namespace refmap::scip
