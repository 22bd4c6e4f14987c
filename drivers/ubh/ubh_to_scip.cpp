#include "drivers/ubh/ubh_to_scip.hpp"

#include <chrono>
#include <cstdio>
#include <stdexcept>

#include "drivers/scip/reply_encoder.hpp"

namespace refmap::ubh {
namespace {

using scip::append_checked_line;
using scip::append_key_value;

constexpr std::int64_t kNsPerMs = 1'000'000;

std::string info_reply(std::string_view command,
                       const std::vector<std::pair<std::string, std::string>>& fields) {
  std::string out(command);
  out.push_back('\n');
  append_checked_line(out, "00");
  for (const auto& [key, value] : fields) append_key_value(out, key, value);
  out.push_back('\n');
  return out;
}

std::string or_unknown(const std::string& s) { return s.empty() ? "unknown" : s; }

// The header's step geometry; a missing key names itself.
void require(int value, const char* key) {
  if (value < 0)
    throw std::invalid_argument(std::string("the UrgBenri header has no usable [") + key + "]");
}

}  // namespace

std::optional<std::int64_t> parse_logtime_ns(std::string_view text) {
  int y = 0, mo = 0, d = 0, h = 0, mi = 0, s = 0, ms = 0, used = 0;
  const std::string t(text);
  if (std::sscanf(t.c_str(), "%4d-%2d-%2d %2d:%2d:%2d%n", &y, &mo, &d, &h, &mi, &s, &used) != 6)
    return std::nullopt;
  std::string_view rest = std::string_view(t).substr(static_cast<std::size_t>(used));
  if (!rest.empty()) {
    int frac_used = 0;
    if (rest.size() != 4 || rest[0] != '.' ||
        std::sscanf(t.c_str() + used, ".%3d%n", &ms, &frac_used) != 1 || frac_used != 4)
      return std::nullopt;
  }
  using namespace std::chrono;
  const year_month_day date{year{y}, month{static_cast<unsigned>(mo)},
                            day{static_cast<unsigned>(d)}};
  if (!date.ok() || h > 23 || mi > 59 || s > 60) return std::nullopt;
  const auto t_point = sys_days{date} + hours{h} + minutes{mi} + seconds{s} + milliseconds{ms};
  return duration_cast<nanoseconds>(t_point.time_since_epoch()).count();
}

ScipSession to_scip_session(const UbhRecording& recording) {
  const UbhHeader& h = recording.header;
  require(h.start_step, "startStep");
  require(h.end_step, "endStep");
  if (h.end_step < h.start_step || h.end_step > 9999)
    throw std::invalid_argument("the UrgBenri header's [startStep]..[endStep] is not a step range");
  if (recording.scans.empty()) throw std::invalid_argument("the UrgBenri recording has no scan");

  ScipSession session;
  scip::MeasurementRequest& req = session.request;
  req.kind = scip::Measurement::ME;  // distance, intensity and (here: one) echo per step
  req.start_step = h.start_step;
  req.end_step = h.end_step;
  req.cluster = h.grouping > 0 ? std::min(h.grouping, 99) : 1;
  req.scan_interval = 0;
  req.num_scans = 0;  // continuous until stopped: scan replies echo 0 remaining

  const std::int64_t t0 = recording.scans.front().timestamp_ms * kNsPerMs;
  session.header.created_host_ns = t0;
  session.header.created_unix_ns = parse_logtime_ns(recording.scans.front().logtime).value_or(0);

  const std::string vv =
      info_reply("VV", {{"VEND", "unknown (UrgBenri recording, " + or_unknown(h.app) + ")"},
                        {"PROD", or_unknown(h.model)},
                        {"FIRM", "unknown"},
                        {"PROT", "SCIP 2.0"},
                        {"SERI", or_unknown(h.serial)}});
  const auto num = [](int v) { return v >= 0 ? std::to_string(v) : std::string("0"); };
  const std::string pp = info_reply("PP", {{"MODL", or_unknown(h.model)},
                                           {"DMIN", num(h.min_distance_mm)},
                                           {"DMAX", num(h.max_distance_mm)},
                                           {"ARES", num(h.total_steps)},
                                           {"AMIN", num(h.start_step)},
                                           {"AMAX", num(h.end_step)},
                                           {"AFRT", num(h.front_step)},
                                           {"SCAN", num(h.motor_speed_rpm)}});
  char time_hex[16];
  std::snprintf(time_hex, sizeof time_hex, "%06llX",
                static_cast<unsigned long long>(recording.scans.front().timestamp_ms & 0xffffff));
  const std::string ii = info_reply("II", {{"MODL", or_unknown(h.model)},
                                           {"LASR", "ON"},
                                           {"SCSP", num(h.motor_speed_rpm)},
                                           {"MESM", or_unknown(h.capture_mode)},
                                           {"SBPS", "unknown"},
                                           {"TIME", time_hex},
                                           {"STAT", "recorded by UrgBenri"}});

  auto& r = session.records;
  using scip::RecordType;
  r.push_back({RecordType::SessionStart, t0, {}});
  for (const auto& [command, reply] : {std::pair{"VV", &vv}, {"PP", &pp}, {"II", &ii}}) {
    r.push_back({RecordType::HostRequest, t0, std::string(command) + "\n"});
    r.push_back({RecordType::SensorBytes, t0, *reply});
  }
  r.push_back({RecordType::DeviceInfo, t0, scip::encode_device_payload(vv, pp, ii)});

  const std::string echo = scip::echo_text(req);
  r.push_back({RecordType::HostRequest, t0, echo + "\n"});
  std::string start;
  scip::append_status_reply(start, echo, "00");
  r.push_back({RecordType::SensorBytes, t0, std::move(start)});

  const scip::MeasurementTraits traits = scip::traits(req.kind);
  std::string scratch;
  for (const UbhScan& scan : recording.scans) {
    std::string reply;
    scip::append_scan_reply(reply, echo, "99", static_cast<std::uint32_t>(scan.timestamp_ms),
                            traits, scan.steps, scratch);
    r.push_back({RecordType::SensorBytes, scan.timestamp_ms * kNsPerMs, std::move(reply)});
  }
  return session;
}

}  // namespace refmap::ubh
