// Formats SCIP 2.0 replies as a sensor sends them (LF only, check characters on every line,
// 64-character data blocks). Used by the simulator, the test peers and the benchmarks.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "drivers/scip/reply.hpp"

namespace refmap::scip {

inline constexpr std::size_t kBlockPayload = 64;

// payload, its check character, LF.
void append_checked_line(std::string& out, std::string_view payload);
// "KEY:value;C" with the check over "KEY:value".
void append_key_value(std::string& out, std::string_view key, std::string_view value);
// Splits `data` into blocks of 64 characters, each with check character and LF.
void append_blocks(std::string& out, std::string_view data);

// The encoded data of one scan: per step its echoes, '&' between echoes of multi-echo commands.
// Steps with more echoes than a single-echo command sends contribute their first echo only.
void append_scan_data(std::string& data, const MeasurementTraits& t,
                      std::span<const StepEchoes> steps);

// The echo text of a request (no terminator), e.g. "NE0000108001000".
std::string echo_text(const MeasurementRequest& request);

// echo LF, status+check LF, LF: a reply without data.
void append_status_reply(std::string& out, std::string_view echo, std::string_view status);

// A complete scan reply: echo, status (99 for continuous, 00 for single shot), timestamp,
// data blocks, empty line. `scratch` is reused to avoid allocation.
void append_scan_reply(std::string& out, std::string_view echo, std::string_view status,
                       std::uint32_t timestamp_ms, const MeasurementTraits& t,
                       std::span<const StepEchoes> steps, std::string& scratch);

}  // namespace refmap::scip
