// libFuzzer target for the UrgBenri .ubh parser: arbitrary text must never crash it, its counts
// must add up, and every scan it keeps must survive the SCIP encoding used by the conversion
// (refmap-capture --from-ubh) unchanged through the driver's ReplyParser.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "drivers/scip/reply_encoder.hpp"
#include "drivers/scip/reply_parser.hpp"
#include "drivers/ubh/ubh_parser.hpp"

namespace {

using namespace refmap;

struct CheckSink : scip::ReplySink {
  const std::vector<scip::StepEchoes>* expected = nullptr;
  int scans = 0;
  void on_reply(const scip::Reply& r) override {
    if (const auto* scan = r.scan()) {
      ++scans;
      if (scan->steps != *expected) std::abort();
    }
  }
  void on_error(const scip::ParseError&) override { std::abort(); }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const ubh::UbhRecording rec = ubh::parse_ubh(text);
  if (rec.issues.size() > ubh::UbhRecording::kMaxIssues) std::abort();
  if (rec.issues.size() > rec.corrupt_lines) std::abort();
  const int expected = rec.header.expected_steps();
  for (const ubh::UbhScan& scan : rec.scans) {
    if (scan.steps.empty()) std::abort();
    if (expected > 0 && scan.steps.size() != static_cast<std::size_t>(expected)) std::abort();
    if (scan.steps.size() > 9999) continue;  // beyond a SCIP request's 4-digit step range
    scip::MeasurementRequest req;
    req.kind = scip::Measurement::ME;
    req.start_step = 0;
    req.end_step = static_cast<int>(scan.steps.size()) - 1;
    std::string reply, scratch;
    const std::string echo = scip::echo_text(req);
    scip::append_scan_reply(reply, echo, "99", static_cast<std::uint32_t>(scan.timestamp_ms),
                            scip::traits(req.kind), scan.steps, scratch);
    CheckSink sink;
    sink.expected = &scan.steps;
    scip::ReplyParser parser;
    parser.feed(reply, sink);
    if (sink.scans != 1) std::abort();
  }
  return 0;
}
