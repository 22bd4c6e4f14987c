#include "drivers/scip/command.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

#include "drivers/scip/status.hpp"

namespace refmap::scip {
namespace {

TEST(Command, DefaultMeasurementIsMultiEchoWithIntensities) {
  EXPECT_EQ(encode_request(MeasurementRequest{}), "NE0000108001000\n");
}

TEST(Command, EncodesEveryMeasurementCommand) {
  MeasurementRequest r{Measurement::GD, 0, 760, 1, 0, 0, ""};
  EXPECT_EQ(encode_request(r), "GD0000076001\n");  // as in uxm-30lx-e-session.cmds
  r = {Measurement::ME, 0, 1080, 1, 1, 1, ""};
  EXPECT_EQ(encode_request(r), "ME0000108001101\n");  // as in utm-30lx-session.cmds
  r = {Measurement::MS, 44, 725, 3, 2, 99, "abc"};
  EXPECT_EQ(encode_request(r), "MS0044072503299;abc\n");
  for (auto kind : {Measurement::GE, Measurement::GS, Measurement::HD, Measurement::HE}) {
    r = {kind, 10, 20, 2, 0, 0, ""};
    EXPECT_EQ(encode_request(r), std::string(code(kind)) + "0010002002\n");
  }
  for (auto kind : {Measurement::MD, Measurement::ND, Measurement::NE}) {
    r = {kind, 10, 20, 2, 1, 5, ""};
    EXPECT_EQ(encode_request(r), std::string(code(kind)) + "0010002002105\n");
  }
}

TEST(Command, EncodesSimpleCommands) {
  EXPECT_EQ(encode_request(Simple::VV), "VV\n");
  EXPECT_EQ(encode_request(Simple::PP), "PP\n");
  EXPECT_EQ(encode_request(Simple::II), "II\n");
  EXPECT_EQ(encode_request(Simple::BM), "BM\n");
  EXPECT_EQ(encode_request(Simple::QT), "QT\n");
  EXPECT_EQ(encode_request(Simple::RS), "RS\n");
  EXPECT_EQ(encode_request(Simple::RT), "RT\n");
  EXPECT_EQ(encode_request(Simple::TM0), "TM0\n");
  EXPECT_EQ(encode_request(Simple::TM1, "t.1"), "TM1;t.1\n");
  EXPECT_EQ(encode_request(Simple::TM2), "TM2\n");
}

TEST(Command, RejectsFieldsThatDoNotFit) {
  EXPECT_THROW(encode_request(MeasurementRequest{Measurement::NE, 0, 10000, 1, 0, 0, ""}),
               std::invalid_argument);
  EXPECT_THROW(encode_request(MeasurementRequest{Measurement::NE, 0, 1080, 100, 0, 0, ""}),
               std::invalid_argument);
  EXPECT_THROW(encode_request(MeasurementRequest{Measurement::MD, 0, 1080, 1, 10, 0, ""}),
               std::invalid_argument);
  EXPECT_THROW(encode_request(Simple::VV, "seventeen-chars-x"), std::invalid_argument);
  EXPECT_THROW(encode_request(Simple::VV, "bad;char"), std::invalid_argument);
}

TEST(Command, ParsesWhatItEncodes) {
  const MeasurementRequest r{Measurement::ND, 100, 900, 4, 3, 12, "id@7"};
  std::string line = encode_request(r);
  line.pop_back();  // the terminator
  const auto parsed = parse_measurement_request(line);
  ASSERT_TRUE(parsed);
  EXPECT_EQ(*parsed, r);
}

TEST(Command, RejectsMalformedRequests) {
  EXPECT_FALSE(parse_measurement_request("NE000010800100"));   // one digit short
  EXPECT_FALSE(parse_measurement_request("NE00001080010000"));  // one digit long
  EXPECT_FALSE(parse_measurement_request("NE0000108001x00"));
  EXPECT_FALSE(parse_measurement_request("XX0000108001000"));
  EXPECT_FALSE(parse_measurement_request("GD000010800100"));    // GD has no interval/scans
  EXPECT_TRUE(parse_measurement_request("GD0000108001"));
}

TEST(Command, StepCountRoundsUpPartialClusters) {
  EXPECT_EQ((MeasurementRequest{Measurement::NE, 0, 1080, 1, 0, 0, ""}.step_count()), 1081);
  EXPECT_EQ((MeasurementRequest{Measurement::NE, 0, 1080, 0, 0, 0, ""}.step_count()), 1081);
  EXPECT_EQ((MeasurementRequest{Measurement::NE, 0, 1080, 2, 0, 0, ""}.step_count()), 541);
  EXPECT_EQ((MeasurementRequest{Measurement::NE, 0, 1080, 3, 0, 0, ""}.step_count()), 361);
  EXPECT_EQ((MeasurementRequest{Measurement::NE, 5, 4, 1, 0, 0, ""}.step_count()), 0);
}

TEST(Status, MessagesNameCommandCodeAndMeaning) {
  EXPECT_EQ(describe_status("NE0000108001000", "05"),
            "NE rejected (status 05): end step smaller than start step");
  EXPECT_EQ(describe_status("BM", "02"), "BM rejected (status 02): laser already on");
  EXPECT_EQ(describe_status("GD0000108001", "10"),
            "GD rejected (status 10): laser is off (send BM first)");
  EXPECT_EQ(describe_status("TM1", "04"), "TM1 rejected (status 04): not in time-adjust mode");
  EXPECT_EQ(describe_status("XY", "0E"), "XY rejected (status 0E): command not defined");
  EXPECT_EQ(describe_status("MD0000108001000", "99"), "MD ok (status 99): normal scan reply");
}

}  // namespace
}  // namespace refmap::scip
