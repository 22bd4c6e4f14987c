#include "drivers/scip/reply_parser.hpp"

#include <cstring>
#include <limits>

#include "drivers/scip/encoding.hpp"

namespace refmap::scip {
namespace {

bool is_upper(char c) { return c >= 'A' && c <= 'Z'; }

// An echo line starts with a command code (two capitals, or '%' and two capitals) and is
// printable; anything else cannot start a reply.
bool plausible_echo(std::string_view line) {
  if (line.size() < 2) return false;
  const std::size_t code_start = line[0] == '%' ? 1 : 0;
  if (line.size() < code_start + 2 || !is_upper(line[code_start]) ||
      !is_upper(line[code_start + 1])) {
    return false;
  }
  for (char c : line)
    if (c < 0x20 || c > 0x7e) return false;
  return true;
}

// Status line: two characters and their check character.
bool valid_status_line(std::string_view line) { return line.size() == 3 && has_valid_check(line); }

// "KEY:value;C": the sum covers "KEY:value"; some firmware also sums the ';'. Accept both.
bool valid_key_value_line(std::string_view line) {
  if (line.size() < 3 || line[line.size() - 2] != ';') return false;
  const char check = line.back();
  return check_character(line.substr(0, line.size() - 2)) == check ||
         check_character(line.substr(0, line.size() - 1)) == check;
}

std::optional<std::uint32_t> parse_hex(std::string_view s) {
  if (s.empty() || s.size() > 8) return std::nullopt;
  std::uint32_t v = 0;
  for (char c : s) {
    int d;
    if (c >= '0' && c <= '9') d = c - '0';
    else if (c >= 'A' && c <= 'F') d = c - 'A' + 10;
    else if (c >= 'a' && c <= 'f') d = c - 'a' + 10;
    else return std::nullopt;
    v = (v << 4) | static_cast<std::uint32_t>(d);
  }
  return v;
}

// A decimal field of PP / II; 0 (absent) when empty or too large for an int (a corrupt field
// that still passed its check character must not overflow).
int to_int(std::string_view s) {
  long long v = 0;
  bool any = false;
  for (char c : s) {
    if (c < '0' || c > '9') break;
    v = v * 10 + (c - '0');
    if (v > std::numeric_limits<int>::max()) return 0;
    any = true;
  }
  return any ? static_cast<int>(v) : 0;
}

}  // namespace

std::string_view to_string(ParseErrorKind kind) {
  switch (kind) {
    case ParseErrorKind::CheckCharacter: return "check_character";
    case ParseErrorKind::Malformed: return "malformed";
    case ParseErrorKind::Oversized: return "oversized";
    case ParseErrorKind::Garbage: return "garbage";
  }
  return "unknown";
}

ReplyParser::ReplyParser() : ReplyParser(Limits{}) {}

ReplyParser::ReplyParser(Limits limits) : limits_(limits) {
  buffer_.reserve(limits_.max_reply_bytes);
  line_ends_.reserve(limits_.max_lines);
  data_.reserve(limits_.max_reply_bytes);
  scan_.steps.reserve(1081);
}

void ReplyParser::reset() {
  buffer_.clear();
  line_ends_.clear();
  line_start_ = 0;
  discarding_ = false;
  discard_line_empty_ = true;
}

std::string_view ReplyParser::line(std::size_t i) const {
  const std::size_t begin = i == 0 ? 0 : line_ends_[i - 1];
  return std::string_view(buffer_).substr(begin, line_ends_[i] - begin);
}

void ReplyParser::report(ReplySink& sink, ParseErrorKind kind, std::string_view echo,
                         std::string message) {
  switch (kind) {
    case ParseErrorKind::CheckCharacter: ++counters_.check_errors; break;
    case ParseErrorKind::Malformed: ++counters_.malformed; break;
    case ParseErrorKind::Oversized: ++counters_.oversized; break;
    case ParseErrorKind::Garbage: ++counters_.garbage; break;
  }
  sink.on_error(ParseError{kind, reply_offset_, std::string(echo), std::move(message)});
}

void ReplyParser::count_skip() {
  ++counters_.skipped_blocks;
  if (in_sync_) ++counters_.resyncs;  // the first skip after a good reply starts a burst
  in_sync_ = false;
}

void ReplyParser::delivered() {
  ++counters_.replies;
  in_sync_ = true;
}

void ReplyParser::start_discarding(ReplySink& sink, std::string message) {
  report(sink, ParseErrorKind::Oversized, {}, std::move(message));
  count_skip();
  buffer_.clear();
  line_ends_.clear();
  line_start_ = 0;
  discarding_ = true;
  discard_line_empty_ = false;
}

void ReplyParser::feed(std::string_view bytes, ReplySink& sink) {
  while (!bytes.empty()) {
    const void* nl = std::memchr(bytes.data(), '\n', bytes.size());
    const std::size_t seg_len =
        nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - bytes.data()) : bytes.size();
    const std::string_view segment = bytes.substr(0, seg_len);

    if (discarding_) {
      if (seg_len > 0) discard_line_empty_ = false;
      if (nl) {
        if (discard_line_empty_) discarding_ = false;  // the empty line: next reply starts here
        discard_line_empty_ = true;
      }
    } else {
      if (buffer_.empty() && line_ends_.empty() && seg_len > 0) reply_offset_ = stream_offset_;
      if (buffer_.size() + seg_len > limits_.max_reply_bytes) {
        start_discarding(sink, "reply longer than " + std::to_string(limits_.max_reply_bytes) +
                                   " bytes without an end; skipped");
        if (nl) discard_line_empty_ = true;  // that line ended; a new one begins
      } else {
        buffer_.append(segment);
        if (nl) end_line(sink);
      }
    }
    const std::size_t consumed = nl ? seg_len + 1 : seg_len;
    stream_offset_ += consumed;
    counters_.bytes += consumed;
    bytes.remove_prefix(consumed);
  }
}

void ReplyParser::end_line(ReplySink& sink) {
  // Tolerate CR LF from devices that send it; the CR is never a data character.
  if (buffer_.size() > line_start_ && buffer_.back() == '\r') buffer_.pop_back();
  const bool empty = buffer_.size() == line_start_;
  if (empty) {
    if (!line_ends_.empty()) decode_reply(sink);
    buffer_.clear();
    line_ends_.clear();
    line_start_ = 0;
    return;
  }
  if (line_ends_.size() == limits_.max_lines) {
    start_discarding(sink, "reply with more than " + std::to_string(limits_.max_lines) +
                               " lines; skipped");
    discard_line_empty_ = true;  // this line ended; wait for an empty one
    return;
  }
  line_ends_.push_back(static_cast<std::uint32_t>(buffer_.size()));
  line_start_ = buffer_.size();
}

void ReplyParser::decode_reply(ReplySink& sink) {
  // Normally the reply starts at line 0. If the first lines are garbage (a corrupted stream,
  // noise after a reconnect) skip to the first echo + valid status pair.
  const std::size_t n = line_ends_.size();
  for (std::size_t first = 0; first + 1 < n; ++first) {
    if (plausible_echo(line(first)) && valid_status_line(line(first + 1))) {
      if (first > 0) {
        count_skip();
        report(sink, ParseErrorKind::Garbage, {},
               std::to_string(first) + " line(s) before a reply skipped");
      }
      decode_from(first, sink);
      return;
    }
  }
  // No reply in it. An echo with a bad status check character is a check error.
  if (line_ends_.size() >= 2 && plausible_echo(line(0)) && line(1).size() == 3) {
    report(sink, ParseErrorKind::CheckCharacter, line(0), "status line check character mismatch");
  } else {
    report(sink, ParseErrorKind::Garbage, {},
           std::to_string(line_ends_.size()) + " line(s) that are not a reply skipped");
  }
  count_skip();
}

void ReplyParser::decode_from(std::size_t first, ReplySink& sink) {
  Reply reply;
  reply.echo = line(first);
  reply.status = line(first + 1).substr(0, 2);
  reply.offset = reply_offset_;
  const std::size_t body = first + 2;

  if (const auto request = parse_measurement_request(reply.echo)) {
    decode_measurement(*request, body, reply, sink);
    return;
  }
  const std::string_view code = reply.echo.substr(0, 2);
  if (reply.ok() && (code == "VV" || code == "PP" || code == "II")) {
    decode_key_values(body, reply, sink);
    return;
  }
  if (reply.ok() && reply.echo.substr(0, 3) == "TM1") {
    decode_time(body, reply, sink);
    return;
  }
  if (measurement_from_code(code) && reply.ok()) {
    report(sink, ParseErrorKind::Malformed, reply.echo, "measurement echo with bad parameters");
    return;
  }
  // Any other reply (BM, QT, RS, an error status, a command unknown to us) has no data.
  delivered();
  if (!reply.ok()) ++counters_.error_status;
  sink.on_reply(reply);
}

void ReplyParser::decode_measurement(const MeasurementRequest& request, std::size_t first,
                                     Reply& reply, ReplySink& sink) {
  const MeasurementTraits t = traits(request.kind);
  const bool has_data = t.continuous ? reply.status == "99" : reply.status == "00";
  if (!has_data) {
    // The start acknowledgement of a continuous command, or an error status: no data.
    delivered();
    if (!reply.ok()) ++counters_.error_status;
    sink.on_reply(reply);
    return;
  }
  if (first >= line_ends_.size()) {
    report(sink, ParseErrorKind::Malformed, reply.echo, "scan reply without timestamp");
    return;
  }
  const std::string_view stamp = line(first);
  if (stamp.size() != 5) {
    report(sink, ParseErrorKind::Malformed, reply.echo, "timestamp line of wrong length");
    return;
  }
  if (!has_valid_check(stamp)) {
    report(sink, ParseErrorKind::CheckCharacter, reply.echo, "timestamp check character mismatch");
    return;
  }
  const auto timestamp = decode_value(stamp.substr(0, 4));
  if (!timestamp) {
    report(sink, ParseErrorKind::Malformed, reply.echo, "timestamp has invalid characters");
    return;
  }

  data_.clear();
  for (std::size_t i = first + 1; i < line_ends_.size(); ++i) {
    const std::string_view block = line(i);
    if (block.size() < 2 || block.size() > 65) {
      report(sink, ParseErrorKind::Malformed, reply.echo,
             "data line " + std::to_string(i - first) + " of length " +
                 std::to_string(block.size()));
      return;
    }
    if (!has_valid_check(block)) {
      report(sink, ParseErrorKind::CheckCharacter, reply.echo,
             "data line " + std::to_string(i - first) + " check character mismatch");
      return;
    }
    data_.append(block.substr(0, block.size() - 1));
  }

  const int step_count = request.step_count();
  scan_.echo = request;
  scan_.timestamp_ms = *timestamp;
  scan_.steps.resize(static_cast<std::size_t>(step_count));
  const std::size_t width = static_cast<std::size_t>(t.distance_width);
  const std::size_t echo_chars = width + (t.has_intensity ? 3 : 0);
  const std::string_view data = data_;
  std::size_t pos = 0;
  for (int s = 0; s < step_count; ++s) {
    StepEchoes& step = scan_.steps[static_cast<std::size_t>(s)];
    step.count = 0;
    for (;;) {
      if (step.count == kMaxEchoes) {
        report(sink, ParseErrorKind::Malformed, reply.echo,
               "step " + std::to_string(s) + " has more than 3 echoes");
        return;
      }
      if (pos + echo_chars > data.size()) {
        report(sink, ParseErrorKind::Malformed, reply.echo,
               "data end at step " + std::to_string(s) + " of " + std::to_string(step_count));
        return;
      }
      const auto range = decode_value(data.substr(pos, width));
      const auto intensity =
          t.has_intensity ? decode_value(data.substr(pos + width, 3)) : std::optional<std::uint32_t>(0);
      if (!range || !intensity) {
        report(sink, ParseErrorKind::Malformed, reply.echo,
               "invalid character at step " + std::to_string(s));
        return;
      }
      step.echo[step.count++] = Echo{*range, *intensity};
      pos += echo_chars;
      if (t.multi_echo && pos < data.size() && data[pos] == '&') {
        ++pos;
        continue;
      }
      break;
    }
  }
  if (pos != data.size()) {
    report(sink, ParseErrorKind::Malformed, reply.echo,
           std::to_string(data.size() - pos) + " data characters after the last step");
    return;
  }
  reply.body = &scan_;
  delivered();
  ++counters_.scans;
  sink.on_reply(reply);
}

void ReplyParser::decode_key_values(std::size_t first, Reply& reply, ReplySink& sink) {
  for (std::size_t i = first; i < line_ends_.size(); ++i) {
    const std::string_view l = line(i);
    if (!valid_key_value_line(l)) {
      report(sink, l.size() >= 3 && l[l.size() - 2] == ';' ? ParseErrorKind::CheckCharacter
                                                             : ParseErrorKind::Malformed,
             reply.echo, "information line " + std::to_string(i - first + 1) + " invalid");
      return;
    }
    const std::string_view text = l.substr(0, l.size() - 2);
    const std::size_t colon = text.find(':');
    if (colon == std::string_view::npos) {
      report(sink, ParseErrorKind::Malformed, reply.echo, "information line without ':'");
      return;
    }
    reply.fields.emplace_back(std::string(text.substr(0, colon)), std::string(text.substr(colon + 1)));
  }
  auto get = [&](std::string_view key) -> std::string {
    for (const auto& [k, v] : reply.fields)
      if (k == key) return v;
    return {};
  };
  const std::string_view code = reply.echo.substr(0, 2);
  if (code == "VV") {
    reply.body = VersionInfo{get("VEND"), get("PROD"), get("FIRM"), get("PROT"), get("SERI")};
  } else if (code == "PP") {
    reply.body = SensorParams{get("MODL"),        to_int(get("DMIN")), to_int(get("DMAX")),
                              to_int(get("ARES")), to_int(get("AMIN")), to_int(get("AMAX")),
                              to_int(get("AFRT")), to_int(get("SCAN"))};
  } else {
    StateInfo info{get("MODL"), get("LASR"), get("SCSP"), get("MESM"), get("SBPS"), get("STAT"), 0};
    const std::string time = get("TIME");
    if (auto hex = parse_hex(time); hex && time.size() == 6) {
      info.time_ms = *hex;
    } else if (auto enc = decode_value(time); enc && time.size() == 4) {
      info.time_ms = *enc;
    }
    reply.body = std::move(info);
  }
  delivered();
  sink.on_reply(reply);
}

void ReplyParser::decode_time(std::size_t first, Reply& reply, ReplySink& sink) {
  if (first >= line_ends_.size() || line(first).size() != 5) {
    report(sink, ParseErrorKind::Malformed, reply.echo, "TM1 reply without a time line");
    return;
  }
  const std::string_view t = line(first);
  if (!has_valid_check(t)) {
    report(sink, ParseErrorKind::CheckCharacter, reply.echo, "TM1 time check character mismatch");
    return;
  }
  const auto value = decode_value(t.substr(0, 4));
  if (!value) {
    report(sink, ParseErrorKind::Malformed, reply.echo, "TM1 time has invalid characters");
    return;
  }
  reply.body = TimeInfo{*value};
  delivered();
  sink.on_reply(reply);
}

}  // namespace refmap::scip
