// Fault injection of refmap-sim (docs/simulator.md, "Fault flags"). Byte-level faults act on
// finished scan replies with a seeded generator, so a run is reproducible from --seed.
#pragma once

#include <cstdint>
#include <string>

#include "tools/sim/rng.hpp"

namespace refmap::sim {

struct FaultConfig {
  std::uint64_t drop_after = 0;     // scans per session, then the link is dropped; 0 = off
  double corrupt_checks = 0.0;      // fraction of data-line check characters corrupted
  std::uint64_t garbage_every = 0;  // a garbage burst after every N-th scan; 0 = off
  std::uint64_t stall_after = 0;    // scans per session before one stall; 0 = off
  double stall_seconds = 0.0;       // host seconds without sending
  double refuse_seconds = 0.0;      // host seconds after start during which connections are reset
  double tm0_fail_seconds = 0.0;    // host seconds after accept during which TM0 answers "10"
  std::uint64_t seed = 0;
};

struct FaultCounters {
  std::uint64_t corrupted_lines = 0;
  std::uint64_t garbage_bursts = 0;
  std::uint64_t drops = 0;
  std::uint64_t stalls = 0;
  std::uint64_t refused = 0;
  std::uint64_t tm0_failures = 0;
};

class ByteFaults {
 public:
  explicit ByteFaults(const FaultConfig& config)
      : config_(config), rng_(mix64(config.seed ^ 0x5C1Fu)) {}

  // `reply` holds one scan reply from offset `begin`: echo, status, timestamp, data lines, empty
  // line. Corrupts data-line check characters (never the LF, never to a valid value).
  void corrupt_data_checks(std::string& reply, std::size_t begin, FaultCounters& counters) {
    if (config_.corrupt_checks <= 0.0) return;
    std::size_t line_start = begin;
    int line_index = 0;
    for (std::size_t i = begin; i < reply.size(); ++i) {
      if (reply[i] != '\n') continue;
      const std::size_t length = i - line_start;
      // Lines 0-2 are echo, status and timestamp; an empty line ends the reply.
      if (line_index >= 3 && length >= 2 && rng_.uniform() < config_.corrupt_checks) {
        char& check = reply[i - 1];
        check = static_cast<char>(0x30 +
                                  ((check - 0x30 + 1 + static_cast<int>(rng_.next() % 63)) & 0x3f));
        ++counters.corrupted_lines;
      }
      ++line_index;
      line_start = i + 1;
    }
  }

  // Called after each scan (1-based count): appends a garbage burst every garbage_every scans.
  // The burst is printable noise with line breaks, ending in an empty line.
  void maybe_garbage(std::uint64_t scans, std::string& out, FaultCounters& counters) {
    if (config_.garbage_every == 0 || scans % config_.garbage_every != 0) return;
    const std::size_t length = 16 + rng_.next() % 240;
    for (std::size_t i = 0; i < length; ++i) {
      const std::uint64_t r = rng_.next();
      out.push_back(r % 17 == 0 ? '\n' : static_cast<char>(0x21 + r % 94));
    }
    out += "\n\n";
    ++counters.garbage_bursts;
  }

 private:
  FaultConfig config_;
  Rng rng_;
};

}  // namespace refmap::sim
