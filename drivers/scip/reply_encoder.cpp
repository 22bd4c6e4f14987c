#include "drivers/scip/reply_encoder.hpp"

#include <algorithm>

#include "drivers/scip/encoding.hpp"

namespace refmap::scip {

void append_checked_line(std::string& out, std::string_view payload) {
  out += payload;
  out.push_back(check_character(payload));
  out.push_back('\n');
}

void append_key_value(std::string& out, std::string_view key, std::string_view value) {
  const std::size_t begin = out.size();
  out += key;
  out.push_back(':');
  out += value;
  const char check = check_character(std::string_view(out).substr(begin));
  out.push_back(';');
  out.push_back(check);
  out.push_back('\n');
}

void append_blocks(std::string& out, std::string_view data) {
  for (std::size_t pos = 0; pos < data.size(); pos += kBlockPayload) {
    append_checked_line(out, data.substr(pos, kBlockPayload));
  }
}

void append_scan_data(std::string& data, const MeasurementTraits& t,
                      std::span<const StepEchoes> steps) {
  for (const StepEchoes& step : steps) {
    // Every step carries at least one value (a sensor reports error codes, never nothing).
    const int echoes = t.multi_echo ? std::max<int>(step.count, 1) : 1;
    for (int e = 0; e < echoes; ++e) {
      const Echo echo = step.count > 0 ? step.echo[static_cast<std::size_t>(e)] : Echo{};
      if (e > 0) data.push_back('&');
      append_encoded(data, echo.range_mm, t.distance_width);
      if (t.has_intensity) append_encoded(data, echo.intensity, 3);
    }
  }
}

std::string echo_text(const MeasurementRequest& request) {
  std::string text = encode_request(request);
  text.pop_back();  // the LF terminator
  return text;
}

void append_status_reply(std::string& out, std::string_view echo, std::string_view status) {
  out += echo;
  out.push_back('\n');
  append_checked_line(out, status);
  out.push_back('\n');
}

void append_scan_reply(std::string& out, std::string_view echo, std::string_view status,
                       std::uint32_t timestamp_ms, const MeasurementTraits& t,
                       std::span<const StepEchoes> steps, std::string& scratch) {
  out += echo;
  out.push_back('\n');
  append_checked_line(out, status);
  scratch.clear();
  append_encoded(scratch, timestamp_ms & 0xffffffu, 4);
  append_checked_line(out, scratch);
  scratch.clear();
  append_scan_data(scratch, t, steps);
  append_blocks(out, scratch);
  out.push_back('\n');
}

}  // namespace refmap::scip
