// The XM430 emulator's state machine on its own, with the caller's clock: control-table rules
// and velocity-mode physics against the servo's documented units (0.229 rpm, 4096 ticks).
#include <gtest/gtest.h>

#include <optional>

#include "drivers/motor/packet.hpp"
#include "tools/sim/motor/xm430_emulator.hpp"

namespace refmap::sim::motor {
namespace {

namespace m = refmap::motor;
namespace a = refmap::motor::address;

struct Reply {
  std::uint8_t error = 0;
  std::vector<std::uint8_t> params;
};

// Sends an encoded instruction through the real parser, returns the parsed reply (if any).
std::optional<Reply> send(Xm430Emulator& emu, const m::PacketBuffer& request, double t) {
  m::PacketParser in;
  in.feed(request.bytes());
  auto packet = in.next();
  EXPECT_TRUE(packet.has_value());
  m::PacketBuffer reply;
  emu.handle(*packet, t, reply);
  if (reply.empty()) return std::nullopt;
  m::PacketParser out;
  out.feed(reply.bytes());
  auto status = out.next();
  EXPECT_TRUE(status && status->is_status());
  return Reply{status->raw_error, {status->params.begin(), status->params.end()}};
}

std::uint8_t write8(Xm430Emulator& emu, std::uint16_t addr, std::uint8_t v, double t) {
  m::PacketBuffer b;
  m::encode_write_u8(1, addr, v, b);
  return send(emu, b, t)->error;
}
std::uint8_t write32(Xm430Emulator& emu, std::uint16_t addr, std::uint32_t v, double t) {
  m::PacketBuffer b;
  m::encode_write_u32(1, addr, v, b);
  return send(emu, b, t)->error;
}

// 44 units x 0.229 rpm = 10.076 rpm = 687.9 ticks/s.
constexpr double kTicksPerSecondAt44 = 44 * 0.229 / 60.0 * 4096;

void spin_up(Xm430Emulator& emu, double t, std::uint8_t watchdog = 0) {
  ASSERT_EQ(write8(emu, a::kOperatingMode, m::kVelocityMode, t), 0);
  ASSERT_EQ(write8(emu, a::kBusWatchdog, watchdog, t), 0);
  ASSERT_EQ(write8(emu, a::kTorqueEnable, 1, t), 0);
  ASSERT_EQ(write32(emu, a::kGoalVelocity, 44, t), 0);
}

TEST(Xm430Emulator, PingAnswersModelAndFirmware) {
  Xm430Emulator emu;
  m::PacketBuffer b;
  m::encode_ping(1, b);
  const auto r = send(emu, b, 0.0);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->params, (std::vector<std::uint8_t>{0xFC, 0x03, 45}));  // 1020
  m::encode_ping(2, b);
  EXPECT_FALSE(send(emu, b, 0.0)) << "another ID's ping is not answered";
}

TEST(Xm430Emulator, VelocityModeAdvancesAtTheGoalVelocity) {
  Xm430Emulator emu;
  spin_up(emu, 1.0);
  emu.advance(3.0);
  EXPECT_NEAR(emu.state().position_ticks, 2.0 * kTicksPerSecondAt44, 1e-6);
  m::PacketBuffer b;
  m::encode_read(1, m::kStateBlockAddress, m::kStateBlockLength, b);
  const auto r = send(emu, b, 3.0);
  ASSERT_TRUE(r);
  ASSERT_EQ(r->params.size(), 16U);
  const m::StateBlock s = m::decode_state_block(r->params.data());
  EXPECT_EQ(s.position, static_cast<std::int32_t>(2.0 * kTicksPerSecondAt44));
  EXPECT_EQ(s.velocity, 44);
  EXPECT_EQ(s.realtime_tick_ms, 3000);
}

TEST(Xm430Emulator, TorqueOffStopsAndEepromIsLockedWhileTorqueIsOn) {
  Xm430Emulator emu;
  spin_up(emu, 0.0);
  EXPECT_EQ(write8(emu, a::kOperatingMode, 3, 0.5), 7) << "access error with torque on";
  EXPECT_EQ(write8(emu, a::kTorqueEnable, 0, 1.0), 0);
  const double at_stop = emu.state().position_ticks;
  emu.advance(5.0);
  EXPECT_DOUBLE_EQ(emu.state().position_ticks, at_stop);
  EXPECT_NEAR(at_stop, kTicksPerSecondAt44, 1e-6);
}

TEST(Xm430Emulator, BusWatchdogStopsTheMotorAndBlocksGoalsUntilCleared) {
  Xm430Emulator emu;
  spin_up(emu, 0.0, 25);  // 500 ms
  emu.advance(2.0);       // no packet since t = 0
  const Xm430State s = emu.state();
  EXPECT_TRUE(s.watchdog_expired);
  EXPECT_NEAR(s.position_ticks, 0.5 * kTicksPerSecondAt44, 1e-6);
  EXPECT_EQ(write32(emu, a::kGoalVelocity, 44, 2.0), 4) << "data range error while expired";
  EXPECT_EQ(write8(emu, a::kBusWatchdog, 0, 2.0), 0);
  EXPECT_EQ(write32(emu, a::kGoalVelocity, 44, 2.0), 0);
  emu.advance(3.0);
  EXPECT_NEAR(emu.state().position_ticks, 1.5 * kTicksPerSecondAt44, 1e-6);
}

TEST(Xm430Emulator, HardwareErrorSetsAlertAndRebootClearsIt) {
  Xm430Emulator emu({.initial_position = 5000});
  spin_up(emu, 0.0);
  emu.set_hardware_error(m::hardware_error::kOverload);
  EXPECT_FALSE(emu.state().torque_enabled);
  const std::uint8_t err = write8(emu, a::kTorqueEnable, 1, 0.1);
  EXPECT_TRUE(m::decode_status_error(err).alert);
  m::PacketBuffer b;
  m::encode_reboot(1, b);
  ASSERT_TRUE(send(emu, b, 0.2));
  const Xm430State s = emu.state();
  EXPECT_EQ(s.hardware_error, 0);
  EXPECT_EQ(s.reboots, 1U);
  // The error stopped the shaft at once (t = 0); the count restarts within a turn.
  EXPECT_EQ(s.present_position, 5000 - 4096);
  EXPECT_DOUBLE_EQ(s.position_ticks, 5000) << "the shaft stays";
}

TEST(Xm430Emulator, BadInstructionsAreAnsweredWithErrors) {
  Xm430Emulator emu;
  m::PacketBuffer b;
  m::encode_instruction(1, static_cast<m::Instruction>(0x77), {}, b);
  EXPECT_EQ(send(emu, b, 0)->error, 2);
  m::encode_read(1, 250, 16, b);
  EXPECT_EQ(send(emu, b, 0)->error, 7);
  EXPECT_EQ(write8(emu, a::kPresentPosition, 1, 0), 7) << "read-only";
  const std::uint8_t ids[] = {3, 1};
  m::encode_sync_read(a::kPresentTemperature, 1, ids, b);
  const auto r = send(emu, b, 0);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->params, (std::vector<std::uint8_t>{35}));
}

}  // namespace
}  // namespace refmap::sim::motor
