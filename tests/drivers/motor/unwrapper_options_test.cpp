#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <numbers>

#include "drivers/motor/angle_unwrapper.hpp"
#include "drivers/motor/dynamixel_options.hpp"

namespace refmap::motor {
namespace {

TEST(AngleUnwrapper, FirstReadingAnchorsAtTheEncoderAngle) {
  AngleUnwrapper u;
  EXPECT_EQ(u.update(1024), 1024);
  EXPECT_NEAR(u.radians(), std::numbers::pi / 2, 1e-12);
}

TEST(AngleUnwrapper, CountsOnThroughTheInt32Wrap) {
  AngleUnwrapper u;
  const std::int32_t max = std::numeric_limits<std::int32_t>::max();
  u.update(max - 10);
  // +20 ticks: the register wraps to min + 9.
  EXPECT_EQ(u.update(std::numeric_limits<std::int32_t>::min() + 9), std::int64_t{max} + 10);
}

TEST(AngleUnwrapper, ReanchorContinuesModuloOneTurn) {
  AngleUnwrapper u;
  u.update(5000);  // 1 turn + 904
  u.reanchor();
  // A rebooted servo counts from within one turn again; the shaft moved 30 ticks meanwhile.
  EXPECT_EQ(u.update(934), 5030);
  // Backwards a little across the turn boundary after another reanchor.
  u.update(4100);  // 5030 + 3166 = 8196 = 2 turns + 4
  u.reanchor();
  EXPECT_EQ(u.update(4090), 8186);  // 4090 = -6 ticks modulo a turn
  EXPECT_EQ(u.update(4100), 8196);  // plain differencing again
}

TEST(DynamixelOptions, DefaultsAreValidAndMatchTheThesis) {
  const DynamixelOptions o;
  EXPECT_EQ(o.validate(), "");
  EXPECT_DOUBLE_EQ(o.rpm, 10.0);
  EXPECT_LE(o.poll_period.count(), 20);  // >= 50 Hz
  EXPECT_EQ(o.bus_watchdog.count(), 500);
}

TEST(DynamixelOptions, ValidateNamesTheBadField) {
  auto bad = [](auto mutate) {
    DynamixelOptions o;
    mutate(o);
    return o.validate();
  };
  EXPECT_NE(bad([](DynamixelOptions& o) { o.device.clear(); }).find("motor.device"),
            std::string::npos);
  EXPECT_NE(bad([](DynamixelOptions& o) { o.baud = 12345; }).find("motor.baud"), std::string::npos);
  EXPECT_NE(bad([](DynamixelOptions& o) { o.id = 253; }).find("motor.id"), std::string::npos);
  EXPECT_NE(bad([](DynamixelOptions& o) { o.rpm = 100; }).find("motor.rpm"), std::string::npos);
  EXPECT_NE(bad([](DynamixelOptions& o) {
              o.poll_period = std::chrono::milliseconds(200);
            }).find("motor.poll_period_ms"),
            std::string::npos);
  EXPECT_NE(bad([](DynamixelOptions& o) {
              o.bus_watchdog = std::chrono::milliseconds(510);
            }).find("motor.bus_watchdog_ms"),
            std::string::npos);
  EXPECT_NE(bad([](DynamixelOptions& o) {
              o.backoff_max = std::chrono::milliseconds(5);
            }).find("motor.backoff_max_ms"),
            std::string::npos);
  EXPECT_NE(bad([](DynamixelOptions& o) { o.ring_capacity = 2; }).find("motor.ring_capacity"),
            std::string::npos);
}

}  // namespace
}  // namespace refmap::motor
