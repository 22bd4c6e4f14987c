#include "drivers/scip/command.hpp"

#include <array>
#include <cctype>
#include <stdexcept>

namespace refmap::scip {
namespace {

constexpr std::array<std::string_view, 10> kMeasurementCodes = {"GD", "GE", "GS", "HD", "HE",
                                                                "MD", "ME", "MS", "ND", "NE"};
constexpr std::array<std::string_view, 10> kSimpleCodes = {"VV", "PP", "II",  "BM",  "QT",
                                                           "RS", "RT", "TM0", "TM1", "TM2"};

void append_digits(std::string& out, int value, int digits, std::string_view field) {
  int limit = 1;
  for (int i = 0; i < digits; ++i) limit *= 10;
  if (value < 0 || value >= limit) {
    throw std::invalid_argument("SCIP request: " + std::string(field) + " = " +
                                std::to_string(value) + " does not fit " +
                                std::to_string(digits) + " digit(s)");
  }
  std::string text = std::to_string(value);
  out.append(static_cast<std::size_t>(digits) - text.size(), '0');
  out += text;
}

std::optional<int> parse_digits(std::string_view text) {
  int value = 0;
  for (char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
    value = value * 10 + (c - '0');
  }
  return value;
}

void append_user_string(std::string& out, std::string_view user) {
  if (user.empty()) return;
  if (user.size() > kMaxUserStringLength || !is_valid_user_string(user)) {
    throw std::invalid_argument("SCIP request: invalid user string '" + std::string(user) + "'");
  }
  out.push_back(';');
  out += user;
}

}  // namespace

MeasurementTraits traits(Measurement kind) {
  switch (kind) {
    case Measurement::GD: return {false, 3, false, false};
    case Measurement::GE: return {false, 3, true, false};
    case Measurement::GS: return {false, 2, false, false};
    case Measurement::HD: return {false, 3, false, true};
    case Measurement::HE: return {false, 3, true, true};
    case Measurement::MD: return {true, 3, false, false};
    case Measurement::ME: return {true, 3, true, false};
    case Measurement::MS: return {true, 2, false, false};
    case Measurement::ND: return {true, 3, false, true};
    case Measurement::NE: return {true, 3, true, true};
  }
  return {false, 3, false, false};
}

std::string_view code(Measurement kind) { return kMeasurementCodes[static_cast<std::size_t>(kind)]; }
std::string_view code(Simple command) { return kSimpleCodes[static_cast<std::size_t>(command)]; }

std::optional<Measurement> measurement_from_code(std::string_view two_letters) {
  for (std::size_t i = 0; i < kMeasurementCodes.size(); ++i) {
    if (kMeasurementCodes[i] == two_letters) return static_cast<Measurement>(i);
  }
  return std::nullopt;
}

int MeasurementRequest::step_count() const {
  if (end_step < start_step) return 0;
  const int c = effective_cluster();
  return (end_step - start_step + 1 + c - 1) / c;
}

bool is_valid_user_string(std::string_view s) {
  for (char c : s) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == ' ' || c == '.' ||
                    c == '_' || c == '+' || c == '-' || c == '@';
    if (!ok) return false;
  }
  return true;
}

std::string encode_request(const MeasurementRequest& r) {
  std::string out(code(r.kind));
  append_digits(out, r.start_step, 4, "start step");
  append_digits(out, r.end_step, 4, "end step");
  append_digits(out, r.cluster, 2, "cluster count");
  if (traits(r.kind).continuous) {
    append_digits(out, r.scan_interval, 1, "scan interval");
    append_digits(out, r.num_scans, 2, "number of scans");
  }
  append_user_string(out, r.user_string);
  out.push_back('\n');
  return out;
}

std::string encode_request(Simple command, std::string_view user_string) {
  std::string out(code(command));
  append_user_string(out, user_string);
  out.push_back('\n');
  return out;
}

std::optional<MeasurementRequest> parse_measurement_request(std::string_view text) {
  if (text.size() < 2) return std::nullopt;
  const auto kind = measurement_from_code(text.substr(0, 2));
  if (!kind) return std::nullopt;
  MeasurementRequest r;
  r.kind = *kind;
  const std::size_t semicolon = text.find(';');
  std::string_view params = text.substr(2, semicolon == std::string_view::npos
                                               ? std::string_view::npos
                                               : semicolon - 2);
  if (semicolon != std::string_view::npos) {
    r.user_string = std::string(text.substr(semicolon + 1));
    if (r.user_string.size() > kMaxUserStringLength) return std::nullopt;
  }
  const bool continuous = traits(r.kind).continuous;
  if (params.size() != (continuous ? 13u : 10u)) return std::nullopt;
  const auto start = parse_digits(params.substr(0, 4));
  const auto end = parse_digits(params.substr(4, 4));
  const auto cluster = parse_digits(params.substr(8, 2));
  if (!start || !end || !cluster) return std::nullopt;
  r.start_step = *start;
  r.end_step = *end;
  r.cluster = *cluster;
  if (continuous) {
    const auto interval = parse_digits(params.substr(10, 1));
    const auto scans = parse_digits(params.substr(11, 2));
    if (!interval || !scans) return std::nullopt;
    r.scan_interval = *interval;
    r.num_scans = *scans;
  }
  return r;
}

}  // namespace refmap::scip
