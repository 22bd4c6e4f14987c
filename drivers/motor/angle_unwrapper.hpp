// Present position (signed 32-bit ticks, 4096 a turn) -> a continuous rig angle. Pure.
//
// Between readings of one session the raw count is differenced modulo 2^32, so the int32 wrap
// does not show. After a reconnect or reboot the count may restart (a rebooted servo reports
// 0..4095 again), so reanchor() makes the next reading continue the angle modulo one turn:
// the encoder is absolute within a turn, and the bus watchdog stops the rig well within half
// a turn of the link going away (10 rpm x 0.5 s = 30 degrees).
#pragma once

#include <cstdint>

#include "drivers/motor/protocol.hpp"

namespace refmap::motor {

class AngleUnwrapper {
 public:
  // Returns the unwrapped angle in ticks; the first reading ever anchors at its raw count.
  std::int64_t update(std::int32_t raw_position) {
    if (!has_last_) {
      ticks_ = raw_position;
      has_last_ = true;
    } else if (reanchor_) {
      std::int64_t delta = floor_mod(raw_position) - floor_mod(ticks_);
      if (delta > kTicksPerTurn / 2) delta -= kTicksPerTurn;
      if (delta <= -kTicksPerTurn / 2) delta += kTicksPerTurn;
      ticks_ += delta;
    } else {
      ticks_ += static_cast<std::int32_t>(static_cast<std::uint32_t>(raw_position) -
                                          static_cast<std::uint32_t>(last_raw_));
    }
    reanchor_ = false;
    last_raw_ = raw_position;
    return ticks_;
  }
  void reanchor() { reanchor_ = true; }
  bool anchored() const { return has_last_; }
  std::int64_t ticks() const { return ticks_; }
  double radians() const { return static_cast<double>(ticks_) * kRadPerTick; }

 private:
  static std::int64_t floor_mod(std::int64_t v) {
    const std::int64_t m = v % kTicksPerTurn;
    return m < 0 ? m + kTicksPerTurn : m;
  }
  bool has_last_ = false;
  bool reanchor_ = false;
  std::int32_t last_raw_ = 0;
  std::int64_t ticks_ = 0;
};

}  // namespace refmap::motor
