#include "drivers/ubh/ubh_parser.hpp"

#include <charconv>
#include <limits>

namespace refmap::ubh {
namespace {

template <typename T>
std::optional<T> parse_number(std::string_view s) {
  T value{};
  const char* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, value);
  if (ec != std::errc() || ptr != end || s.empty()) return std::nullopt;
  return value;
}

std::optional<std::uint32_t> parse_field(std::string_view s) {
  const auto v = parse_number<std::uint32_t>(s);
  if (!v || *v > kMaxValue) return std::nullopt;
  return v;
}

// `[key]` with a non-empty key of printable characters, else nullopt.
std::optional<std::string_view> bracket_key(std::string_view line) {
  if (line.size() < 3 || line.front() != '[' || line.back() != ']') return std::nullopt;
  const std::string_view key = line.substr(1, line.size() - 2);
  for (const char c : key)
    if (c == '[' || c == ']' || static_cast<unsigned char>(c) < 0x20) return std::nullopt;
  return key;
}

std::string shorten(std::string_view s) {
  constexpr std::size_t kShown = 40;
  return s.size() <= kShown ? std::string(s) : std::string(s.substr(0, kShown)) + "...";
}

}  // namespace

int UbhHeader::expected_steps() const {
  if (start_step < 0 || end_step < start_step) return 0;
  const int group = grouping > 0 ? grouping : 1;
  return (end_step - start_step + group) / group;
}

std::optional<std::vector<scip::StepEchoes>> parse_scan_values(std::string_view value,
                                                               std::string* why) {
  const auto fail = [&](std::string message) -> std::optional<std::vector<scip::StepEchoes>> {
    if (why) *why = std::move(message);
    return std::nullopt;
  };
  std::vector<scip::StepEchoes> steps;
  while (!value.empty()) {
    const std::size_t semi = value.find(';');
    const std::string_view pair = value.substr(0, semi);
    value = semi == std::string_view::npos ? std::string_view{} : value.substr(semi + 1);
    // A trailing ';' ends the list; an empty pair anywhere else would shift every later step.
    if (pair.empty() && value.empty()) break;
    const std::size_t bar = pair.find('|');
    if (bar == std::string_view::npos)
      return fail("step " + std::to_string(steps.size()) + ": '" + shorten(pair) +
                  "' is not distance|intensity");
    const auto range = parse_field(pair.substr(0, bar));
    const auto intensity = parse_field(pair.substr(bar + 1));
    if (!range || !intensity)
      return fail("step " + std::to_string(steps.size()) + ": '" + shorten(pair) +
                  "' is not two numbers of at most 262143");
    scip::StepEchoes step;
    step.count = 1;
    step.echo[0] = {*range, *intensity};
    steps.push_back(step);
  }
  if (steps.empty()) return fail("no distance|intensity pair");
  return steps;
}

void UbhParser::corrupt(std::string message) {
  ++out_.corrupt_lines;
  if (out_.issues.size() < UbhRecording::kMaxIssues)
    out_.issues.push_back({out_.lines, std::move(message)});
}

void UbhParser::skip_scan() {
  if (scan_ || skipping_) ++out_.skipped_scans;
  scan_.reset();
  skipping_ = false;
}

void UbhParser::feed_line(std::string_view line) {
  ++out_.lines;
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  const auto key = bracket_key(line);
  if (pending_ != Pending::None) {
    if (!key) {
      on_value(line);
      pending_ = Pending::None;
      return;
    }
    // A key where a value was due: the previous key lost its value.
    corrupt("[" + pending_key_ + "] (the line before) has no value");
    if (pending_ == Pending::Timestamp || pending_ == Pending::Logtime || pending_ == Pending::Scan)
      skip_scan();
    pending_ = Pending::None;
  }
  if (key) {
    on_key(*key);
  } else if (!line.empty()) {
    corrupt("'" + shorten(line) + "' is neither [key] nor the value of one");
  }
}

void UbhParser::on_key(std::string_view key) {
  pending_key_.assign(key);
  if (key == "timestamp") {
    in_scans_ = true;
    if (scan_ || skipping_) {
      corrupt("[timestamp] before the previous scan's [scan]");
      skip_scan();
    }
    pending_ = Pending::Timestamp;
  } else if (key == "logtime") {
    pending_ = Pending::Logtime;
  } else if (key == "scan") {
    pending_ = Pending::Scan;
  } else if (!in_scans_) {
    pending_ = Pending::Header;
  } else {
    ++out_.unknown_keys;
    pending_ = Pending::Unknown;
  }
}

void UbhParser::on_value(std::string_view value) {
  switch (pending_) {
    case Pending::Header:
      on_header_value(value);
      break;
    case Pending::Timestamp:
      if (const auto t = parse_number<std::int64_t>(value); t && *t >= 0) {
        scan_.emplace();
        scan_->timestamp_ms = *t;
      } else {
        corrupt("[timestamp] '" + shorten(value) + "' is not a count of milliseconds");
        skipping_ = true;
      }
      break;
    case Pending::Logtime:
      if (scan_) scan_->logtime.assign(value);
      break;
    case Pending::Scan:
      on_scan_value(value);
      break;
    case Pending::Unknown:
    case Pending::None:
      break;
  }
}

void UbhParser::on_header_value(std::string_view value) {
  UbhHeader& h = out_.header;
  h.keys.emplace_back(pending_key_, std::string(value));
  const std::pair<const char*, int*> numbers[] = {{"frontStep", &h.front_step},
                                                  {"minDistance", &h.min_distance_mm},
                                                  {"maxDistance", &h.max_distance_mm},
                                                  {"motorSpeed", &h.motor_speed_rpm},
                                                  {"totalSteps", &h.total_steps},
                                                  {"scanMsec", &h.scan_msec},
                                                  {"startStep", &h.start_step},
                                                  {"endStep", &h.end_step},
                                                  {"grouping", &h.grouping}};
  for (const auto& [name, field] : numbers) {
    if (pending_key_ != name) continue;
    const auto v = parse_number<int>(value);
    if (v && *v >= 0) {
      *field = *v;
    } else {
      corrupt("[" + pending_key_ + "] '" + shorten(value) + "' is not a non-negative integer");
    }
    return;
  }
  if (pending_key_ == "model") h.model.assign(value);
  if (pending_key_ == "serialNumber") h.serial.assign(value);
  if (pending_key_ == "captureMode") h.capture_mode.assign(value);
  if (pending_key_ == "appName") h.app = std::string(value) + (h.app.empty() ? "" : " " + h.app);
  if (pending_key_ == "appVersion") h.app += (h.app.empty() ? "" : " ") + std::string(value);
}

void UbhParser::on_scan_value(std::string_view value) {
  if (!scan_) {
    if (!skipping_) corrupt("[scan] without a [timestamp]");
    ++out_.skipped_scans;
    skipping_ = false;
    return;
  }
  std::string why;
  auto steps = parse_scan_values(value, &why);
  const int expected = out_.header.expected_steps();
  if (steps && expected > 0 && steps->size() != static_cast<std::size_t>(expected)) {
    why = std::to_string(steps->size()) + " steps where the header's start/end/grouping give " +
          std::to_string(expected);
    steps.reset();
  }
  if (!steps) {
    corrupt("[scan] of timestamp " + std::to_string(scan_->timestamp_ms) + ": " + why);
    skip_scan();
    return;
  }
  scan_->steps = std::move(*steps);
  out_.scans.push_back(std::move(*scan_));
  scan_.reset();
}

UbhRecording UbhParser::finish() {
  if (pending_ != Pending::None) {
    corrupt("[" + pending_key_ + "] has no value at the end of the input");
    pending_ = Pending::None;
  }
  if (scan_ || skipping_) {
    corrupt("the last scan has no [scan] line");
    skip_scan();
  }
  UbhRecording done = std::move(out_);
  out_ = UbhRecording{};
  in_scans_ = false;
  return done;
}

UbhRecording parse_ubh(std::string_view text) {
  UbhParser parser;
  while (!text.empty()) {
    const std::size_t nl = text.find('\n');
    parser.feed_line(text.substr(0, nl));
    text = nl == std::string_view::npos ? std::string_view{} : text.substr(nl + 1);
  }
  return parser.finish();
}

}  // namespace refmap::ubh
