#include "tools/sim/sensor_state.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "drivers/scip/encoding.hpp"
#include "drivers/scip/reply_encoder.hpp"

namespace refmap::sim {
namespace {

using scip::StepEchoes;

constexpr std::uint32_t kDmin = 23;
constexpr std::uint32_t kClockMask = 0xFFFFFFu;  // 24-bit timer (spec 2.9)
constexpr std::uint32_t kMax2Char = (1u << 12) - 1;
constexpr std::uint32_t kMax3Char = (1u << 18) - 1;

// Command codes the simulator knows (spec Tables 1 and 2, SCIP 2.0 section 8).
enum class Code : std::uint8_t {
  unknown,
  VV,
  PP,
  II,
  ST,
  BM,
  QT,
  SL,
  RS,
  RT,
  RB,
  TM,
  SS,
  CR,
  HS,
  measurement
};

struct Identified {
  Code code = Code::unknown;
  std::size_t length = 0;  // characters of the command code
};

Identified identify(std::string_view line) {
  if (line.size() >= 3 && line[0] == '%') {
    if (line.substr(0, 3) == "%ST") return {Code::ST, 3};
    if (line.substr(0, 3) == "%SL") return {Code::SL, 3};
    return {};
  }
  if (line.size() < 2) return {};
  const std::string_view c = line.substr(0, 2);
  if (scip::measurement_from_code(c)) return {Code::measurement, 2};
  static constexpr std::array<std::pair<std::string_view, Code>, 12> kCodes = {{{"VV", Code::VV},
                                                                                {"PP", Code::PP},
                                                                                {"II", Code::II},
                                                                                {"BM", Code::BM},
                                                                                {"QT", Code::QT},
                                                                                {"RS", Code::RS},
                                                                                {"RT", Code::RT},
                                                                                {"RB", Code::RB},
                                                                                {"TM", Code::TM},
                                                                                {"SS", Code::SS},
                                                                                {"CR", Code::CR},
                                                                                {"HS", Code::HS}}};
  for (const auto& [text, code] : kCodes)
    if (c == text) return {code, 2};
  return {};
}

bool all_digits(std::string_view s) {
  return std::all_of(s.begin(), s.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
}

int digits_value(std::string_view s) {
  int v = 0;
  for (char ch : s) v = v * 10 + (ch - '0');
  return v;
}

bool is_error(const StepEchoes& s) { return s.count == 0 || s.echo[0].range_mm < kDmin; }
std::uint32_t first_range(const StepEchoes& s) { return s.count == 0 ? 0 : s.echo[0].range_mm; }

// Spec 2.10.1: a value beyond what the encoding carries is reported as the maximum.
StepEchoes clamp_for(const StepEchoes& s, const scip::MeasurementTraits& t) {
  StepEchoes c = s;
  const std::uint32_t dmax = t.distance_width == 2 ? kMax2Char : kMax3Char;
  for (auto& e : c.echo) {
    e.range_mm = std::min(e.range_mm, dmax);
    e.intensity = std::min(e.intensity, kMax3Char);
  }
  return c;
}

std::string_view state_code(SensorMode mode) {  // spec Table 7
  switch (mode) {
    case SensorMode::standby:
      return "000";
    case SensorMode::time_adjust:
      return "002";
    case SensorMode::single_scan:
      return "003";
    case SensorMode::multi_scan:
      return "004";
    case SensorMode::sleep:
      return "005";
  }
  return "000";
}

std::string_view mode_name(SensorMode mode) {
  switch (mode) {
    case SensorMode::standby:
      return "Idle";
    case SensorMode::time_adjust:
      return "Time Adjustment";
    case SensorMode::single_scan:
      return "Single Scan";
    case SensorMode::multi_scan:
      return "Multi Scan";
    case SensorMode::sleep:
      return "Sleep";
  }
  return "Idle";
}

}  // namespace

void cluster_steps(std::span<const StepEchoes> full, int start, int end, int cluster,
                   std::vector<StepEchoes>& out) {
  out.clear();
  const int c = std::max(cluster, 1);
  for (int first = start; first <= end; first += c) {
    const int last = std::min(first + c - 1, end);
    const StepEchoes* best = &full[static_cast<std::size_t>(first - kAmin)];
    for (int s = first + 1; s <= last; ++s) {
      const StepEchoes& cand = full[static_cast<std::size_t>(s - kAmin)];
      // A real distance beats any error code; otherwise the smaller value wins.
      const bool better = is_error(*best) != is_error(cand)
                              ? is_error(*best)
                              : first_range(cand) < first_range(*best);
      if (better) best = &cand;
    }
    out.push_back(*best);
  }
}

SensorState::SensorState(ScanRenderer& renderer, SensorConfig config)
    : renderer_(renderer), config_(std::move(config)), full_(kStepCount) {
  // clock_ms() = virtual - zero must read clock_start_ms at virtual time 0.
  clock_zero_ms_ = static_cast<std::uint64_t>(0) - config_.clock_start_ms;
}

void SensorState::begin_session() {
  mode_ = SensorMode::standby;
  session_started_ = false;
  ended_ = false;
  reboot_ = false;
  rb_pending_ = false;
  tm0_blocked_ = false;
}

std::uint32_t SensorState::clock_ms() const {
  return static_cast<std::uint32_t>((virtual_ms_ - clock_zero_ms_) & kClockMask);
}

void SensorState::advance_to(std::uint64_t virtual_ms) {
  virtual_ms_ = std::max(virtual_ms_, virtual_ms);
}

void SensorState::reset_clock() { clock_zero_ms_ = virtual_ms_; }

void SensorState::handle_request(std::string_view line, std::string& out) {
  if (line.empty()) return;  // a bare terminator (clients send one to flush): no reply
  const bool after_rb = std::exchange(rb_pending_, false);
  const Identified id = identify(line);
  auto status = [&](std::string_view s) { scip::append_status_reply(out, line, s); };
  // Spec 3.3.2, priority 2: an unknown command.
  if (id.code == Code::unknown) return status("0E");

  const std::string_view rest = line.substr(id.length);
  const std::size_t semicolon = rest.find(';');
  const std::string_view params = rest.substr(0, semicolon);
  const std::string_view user =
      semicolon == std::string_view::npos ? std::string_view{} : rest.substr(semicolon + 1);

  // Priority 7: a known command the current state does not accept (Figure 11).
  const SensorMode m = mode_;
  bool denied = false;
  switch (id.code) {
    case Code::PP:
      denied = m == SensorMode::time_adjust;
      break;  // spec 3.22
    case Code::BM:
      denied = m == SensorMode::time_adjust || m == SensorMode::sleep;
      break;
    case Code::SL:
      denied = m == SensorMode::time_adjust || m == SensorMode::multi_scan;
      break;
    case Code::measurement: {
      const bool continuous =
          scip::traits(*scip::measurement_from_code(line.substr(0, 2))).continuous;
      denied = continuous ? (m == SensorMode::time_adjust || m == SensorMode::sleep)
                          : m != SensorMode::single_scan;  // laser off (spec 3.5)
      break;
    }
    case Code::TM:  // TM0 cannot start while streaming or asleep
      denied = !params.empty() && params[0] == '0' &&
               (m == SensorMode::multi_scan || m == SensorMode::sleep);
      break;
    default:
      break;
  }
  if (denied) return status("10");
  // Priorities 8 and 9: the user string (spec 2.3: at most 16 characters of a fixed set).
  if (user.size() > scip::kMaxUserStringLength) return status("0G");
  if (!scip::is_valid_user_string(user)) return status("0H");

  // Priorities 10 and 11: the parameter length each command expects.
  std::size_t expected = 0;
  if (id.code == Code::TM) expected = 1;
  if (id.code == Code::measurement)
    expected = scip::traits(*scip::measurement_from_code(line.substr(0, 2))).continuous ? 13 : 10;
  if (id.code == Code::SS) expected = 6;
  if (id.code == Code::CR) expected = 2;
  if (id.code == Code::HS) expected = 1;
  if (params.size() < expected) return status("0C");
  if (params.size() > expected) return status("0D");

  switch (id.code) {
    case Code::VV:
    case Code::PP:
    case Code::II:
      return append_info(line, out);
    case Code::ST:  // spec 3.13: status 00 and the state code of Table 7
      status("00");
      out.pop_back();
      scip::append_checked_line(out, state_code(mode_));
      out.push_back('\n');
      return;
    case Code::BM:  // spec 3.14
      if (mode_ != SensorMode::standby) return status("02");
      mode_ = SensorMode::single_scan;
      return status("00");
    case Code::QT:  // spec 3.15; also leaves time adjustment and sleep (scip.md)
      mode_ = SensorMode::standby;
      return status("00");
    case Code::SL:  // spec 3.16
      mode_ = SensorMode::sleep;
      return status("00");
    case Code::RS:  // spec 3.17, 3.18: standby, laser off, timer to zero
    case Code::RT:
      mode_ = SensorMode::standby;
      reset_clock();
      return status("00");
    case Code::RB:  // spec 3.19: 01 for the first request, 00 for a second one in a row
      if (!after_rb) {
        rb_pending_ = true;
        return status("01");
      }
      status("00");
      mode_ = SensorMode::standby;
      reset_clock();
      reboot_ = true;
      return;
    case Code::TM:
      return handle_tm(line, params, out);
    case Code::measurement:
      return handle_measurement(line, params, out);
    // Nothing can be changed on this product (spec 3.4): SCIP 2.0 sections 8.7-8.9.
    case Code::SS:
      return status("04");
    case Code::CR:
      return status("04");
    case Code::HS:
      return status("03");
    case Code::unknown:
      break;
  }
}

void SensorState::handle_tm(std::string_view line, std::string_view params, std::string& out) {
  auto status = [&](std::string_view s) { scip::append_status_reply(out, line, s); };
  switch (params[0]) {  // spec 3.20, Table 16
    case '0':
      if (mode_ == SensorMode::time_adjust) return status("02");
      if (tm0_blocked_) return status(kTm0BootStatus);
      mode_ = SensorMode::time_adjust;  // the laser goes off (SCIP 2.0 section 8.6)
      return status("00");
    case '1': {
      if (mode_ != SensorMode::time_adjust) return status("04");
      status("00");
      out.pop_back();
      scratch_.clear();
      scip::append_encoded(scratch_, clock_ms(), 4);
      scip::append_checked_line(out, scratch_);
      out.push_back('\n');
      return;
    }
    case '2':
      if (mode_ != SensorMode::time_adjust) return status("03");
      mode_ = SensorMode::standby;
      return status("00");
    default:
      return status("01");
  }
}

void SensorState::handle_measurement(std::string_view line, std::string_view params,
                                     std::string& out) {
  auto status = [&](std::string_view s) { scip::append_status_reply(out, line, s); };
  const bool continuous = params.size() == 13;
  // Parameter statuses 01-07 (SCIP 2.0 section 8.1), checked in field order.
  if (!all_digits(params.substr(0, 4))) return status("01");
  if (!all_digits(params.substr(4, 4))) return status("02");
  if (!all_digits(params.substr(8, 2))) return status("03");
  const int start = digits_value(params.substr(0, 4));
  const int end = digits_value(params.substr(4, 4));
  if (end > kAmax || start < kAmin) return status("04");
  if (end < start) return status("05");
  if (continuous && !all_digits(params.substr(10, 1))) return status("06");
  if (continuous && !all_digits(params.substr(11, 2))) return status("07");
  const auto request = scip::parse_measurement_request(line);
  if (!request) return status("0C");  // not reachable: every field was checked above

  if (!continuous) {  // spec 3.5: the latest complete scan
    std::uint32_t stamp = 0;
    if (!measure(*request, stamp)) return status("10");
    scip::append_scan_reply(out, line, "00", stamp, scip::traits(request->kind), groups_, scratch_);
    return;
  }
  // Spec 3.9: accepted with status 00, then one scan reply per measured scan.
  status("00");
  mode_ = SensorMode::multi_scan;
  stream_.request = *request;
  stream_.echo = std::string(line);
  stream_.remaining = request->num_scans == 0 ? -1 : request->num_scans;
  stream_.skip = 0;
}

bool SensorState::scan_period(std::string& out) {
  if (mode_ != SensorMode::multi_scan || ended_) {
    virtual_ms_ += kScanPeriodMs;
    return false;
  }
  if (stream_.skip > 0) {  // spec 3.9: scans to skip after each measured scan
    --stream_.skip;
    virtual_ms_ += kScanPeriodMs;
    return false;
  }
  std::uint32_t stamp = 0;
  if (!measure(stream_.request, stamp)) return false;
  if (stream_.remaining > 0) --stream_.remaining;
  // Spec 3.9: the echo carries the scans still to come (0 for the last and when unlimited).
  const int pending = std::max(stream_.remaining, 0);
  stream_.echo[13] = static_cast<char>('0' + pending / 10);
  stream_.echo[14] = static_cast<char>('0' + pending % 10);
  scip::append_scan_reply(out, stream_.echo, "99", stamp, scip::traits(stream_.request.kind),
                          groups_, scratch_);
  stream_.skip = stream_.request.scan_interval;
  if (stream_.remaining == 0) mode_ = SensorMode::standby;  // Figure 11: last scan response
  return true;
}

bool SensorState::measure(const scip::MeasurementRequest& request, std::uint32_t& stamp) {
  if (!session_started_) {
    session_started_ = true;
    session_start_ms_ = virtual_ms_;
  }
  double t = static_cast<double>(virtual_ms_ - session_start_ms_) / 1000.0;
  const double duration = renderer_.duration_s();
  switch (config_.trajectory_end) {
    case TrajectoryEnd::hold:
      // Time goes on; the robot stands at its last pose (Trajectory::pose_at holds it there).
      // So each scan has its own sensor noise, and a rig turned at a constant rate keeps
      // turning, as a real one does: clamping the time froze the rig at its angle of the last
      // pose and sent that one tilted scan plane for ever (issue 15).
      break;
    case TrajectoryEnd::loop:
      t = duration > 0.0 ? std::fmod(t, duration) : 0.0;
      break;
    case TrajectoryEnd::once:
      if (t > duration) {
        ended_ = true;
        return false;
      }
      break;
  }
  stamp = clock_ms();  // the stamp marks step 0 of the scan (docs/simulator.md)
  renderer_.render(t, full_);
  renderer_.stamped(stamp);
  const scip::MeasurementTraits traits = scip::traits(request.kind);
  cluster_steps(full_, request.start_step, request.end_step, request.effective_cluster(), groups_);
  for (StepEchoes& g : groups_) g = clamp_for(g, traits);
  virtual_ms_ += kScanPeriodMs;
  return true;
}

void SensorState::append_info(std::string_view line, std::string& out) const {
  scip::append_status_reply(out, line, "00");
  out.pop_back();  // the key:value lines come before the terminating empty line
  const SensorIdentity& id = config_.identity;
  switch (line[0]) {
    case 'V':  // spec 3.21, Table 18
      scip::append_key_value(out, "VEND", id.vendor);
      scip::append_key_value(out, "PROD", id.product);
      scip::append_key_value(out, "FIRM", id.firmware);
      scip::append_key_value(out, "PROT", id.protocol);
      scip::append_key_value(out, "SERI", id.serial);
      break;
    case 'P':  // spec 3.22, Table 20
      scip::append_key_value(out, "MODL", id.model);
      scip::append_key_value(out, "DMIN", "23");
      scip::append_key_value(out, "DMAX", "60000");
      scip::append_key_value(out, "ARES", "1440");
      scip::append_key_value(out, "AMIN", std::to_string(kAmin));
      scip::append_key_value(out, "AMAX", std::to_string(kAmax));
      scip::append_key_value(out, "AFRT", "540");
      scip::append_key_value(out, "SCAN", "2400");
      break;
    default: {  // II: spec 3.23, Table 22; TIME as 6 hex digits (UTM models)
      const bool laser = mode_ == SensorMode::single_scan || mode_ == SensorMode::multi_scan;
      std::array<char, 8> hex{};
      std::snprintf(hex.data(), hex.size(), "%06X", static_cast<unsigned>(clock_ms()));
      scip::append_key_value(out, "MODL", id.model);
      scip::append_key_value(out, "LASR", laser ? "ON" : "OFF");
      scip::append_key_value(out, "SCSP", "2400");
      scip::append_key_value(out, "MESM",
                             std::string(state_code(mode_)) + " " + std::string(mode_name(mode_)));
      scip::append_key_value(out, "SBPS", "Ethernet 100 [Mbps]");
      scip::append_key_value(out, "TIME", hex.data());
      scip::append_key_value(out, "STAT", "Stable 000 stable");
      break;
    }
  }
  out.push_back('\n');
}

}  // namespace refmap::sim
