// refmap-scip-dump FILE [--json]: decodes a capture file, a plain byte file of sensor output or
// a UrgBenri .ubh recording and prints one line per reply (JSON objects with --json).
// Documented in docs/tools.md.
//
// Exit status: 0 if at least one reply was decoded (damage is reported on stderr), 1 if
// nothing could be decoded, 2 for a usage error or a file that cannot be opened.
#include <algorithm>
#include <boost/program_options.hpp>
#include <cstdint>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "drivers/scip/capture.hpp"
#include "drivers/scip/reply_parser.hpp"
#include "drivers/scip/status.hpp"
#include "drivers/ubh/ubh_file.hpp"
#include "drivers/ubh/ubh_to_scip.hpp"
#include "version/build_info.hpp"

namespace po = boost::program_options;
using json = nlohmann::ordered_json;  // keys in the order written: command first
using namespace refmap::scip;

namespace {

// Range values below DMIN are error codes (SCIP 2.0 standard, table 4: UTM-30LX).
std::string_view range_error_meaning(std::uint32_t code) {
  switch (code) {
    case 1:
      return "no object in the range";
    case 2:
      return "object too near (internal error)";
    case 3:
      return "measurement error (may be interference)";
    case 4:
      return "object out of range at the near end";
    case 5:
      return "other error";
  }
  return "unknown error code";
}

// Ends a reply cut off by a reconnect or the end of the input, so that the parser reports it;
// between replies it is harmless.
constexpr std::string_view kEndOfReply = "\n\n";

class Dumper : public ReplySink {
 public:
  Dumper(bool as_json, bool capture) : json_(as_json), capture_(capture) {}

  // Called before each sensor-bytes record is fed: maps stream offsets back to the file.
  void begin_record(std::uint64_t stream_offset, const CaptureRecord& record,
                    std::uint64_t session) {
    segments_.push_back({stream_offset, record.payload_offset});
    host_time_ns_ = record.host_time_ns;
    session_ = session;
  }

  // The LFs fed to end a cut-off reply are not input: offsets exclude them.
  void add_synthetic_bytes(std::uint64_t n) { synthetic_ += n; }

  void on_reply(const Reply& reply) override {
    ++decoded_;
    const std::uint64_t offset = reply.offset - synthetic_;
    json j;
    j["command"] = std::string(reply.echo);
    j["status"] = std::string(reply.status);
    j["status_message"] = status_meaning(reply.echo, reply.status);
    j["offset"] = offset;
    if (capture_) {
      j["file_offset"] = file_offset(reply.offset);
      j["host_time_ns"] = host_time_ns_;
      j["session"] = session_;
    }
    std::string summary;
    std::visit([&](const auto& body) { summary = describe(body, reply, j); }, reply.body);
    if (json_) {
      std::cout << j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    } else {
      std::cout << "offset " << offset << ": " << reply.echo << ' ' << reply.status << " ("
                << j["status_message"].get<std::string>() << ")" << summary << '\n';
    }
  }

  void on_error(const ParseError& e) override {
    ++errors_;
    std::cerr << "refmap-scip-dump: error at offset " << e.offset - synthetic_;
    if (capture_) std::cerr << " (file offset " << file_offset(e.offset) << ")";
    std::cerr << ": " << to_string(e.kind) << ": " << e.message;
    if (!e.echo.empty()) std::cerr << " [reply " << e.echo << "]";
    std::cerr << '\n';
  }

  std::uint64_t decoded() const { return decoded_; }
  std::uint64_t errors() const { return errors_; }

 private:
  std::string describe(std::monostate, const Reply&, json&) { return {}; }

  std::string describe(const VersionInfo&, const Reply& r, json& j) { return fields(r, j); }
  std::string describe(const StateInfo& s, const Reply& r, json& j) {
    j["time_ms"] = s.time_ms;
    return fields(r, j);
  }
  std::string describe(const SensorParams& p, const Reply& r, json& j) {
    if (p.dmin_mm > 0) dmin_ = static_cast<std::uint32_t>(p.dmin_mm);
    return fields(r, j);
  }
  std::string describe(const TimeInfo& t, const Reply&, json& j) {
    j["timestamp_ms"] = t.timestamp_ms;
    return " time " + std::to_string(t.timestamp_ms) + " ms";
  }

  std::string describe(const Scan* scan, const Reply&, json& j) {
    const bool intensity = scan->has_intensity();
    json ranges = json::array(), intensities = json::array(), errors = json::array();
    std::size_t error_count = 0;
    for (std::size_t i = 0; i < scan->steps.size(); ++i) {
      const StepEchoes& step = scan->steps[i];
      json r = json::array(), in = json::array();
      for (int e = 0; e < step.count; ++e) {
        const Echo& echo = step.echo[static_cast<std::size_t>(e)];
        if (echo.is_error(dmin_)) {
          r.push_back(nullptr);
          ++error_count;
          errors.push_back({{"step", scan->first_step() + static_cast<int>(i) * scan->cluster()},
                            {"index", i},
                            {"echo", e + 1},
                            {"code", echo.range_mm},
                            {"meaning", range_error_meaning(echo.range_mm)}});
        } else {
          r.push_back(echo.range_mm);
        }
        in.push_back(echo.intensity);
      }
      ranges.push_back(std::move(r));
      if (intensity) intensities.push_back(std::move(in));
    }
    j["timestamp_ms"] = scan->timestamp_ms;
    j["first_step"] = scan->first_step();
    j["cluster"] = scan->cluster();
    j["step_count"] = scan->steps.size();
    if (traits(scan->echo.kind).continuous) j["remaining_scans"] = scan->echo.num_scans;
    j["dmin_mm"] = dmin_;
    j["ranges_mm"] = std::move(ranges);
    if (intensity) j["intensities"] = std::move(intensities);
    j["errors"] = std::move(errors);
    return " scan t=" + std::to_string(scan->timestamp_ms) + " ms, " +
           std::to_string(scan->steps.size()) + " steps from " +
           std::to_string(scan->first_step()) + ", cluster " + std::to_string(scan->cluster()) +
           (intensity ? ", intensities" : "") + ", " + std::to_string(error_count) +
           " error code(s)";
  }

  static std::string fields(const Reply& r, json& j) {
    json f = json::object();
    std::string line;
    for (const auto& [key, value] : r.fields) {
      f[key] = value;
      line += ' ' + key + '=' + value + ';';
    }
    j["fields"] = std::move(f);
    return line;
  }

  std::uint64_t file_offset(std::uint64_t stream_offset) const {
    // The last segment starting at or before the offset holds its byte.
    auto it = std::upper_bound(segments_.begin(), segments_.end(), stream_offset,
                               [](std::uint64_t o, const Segment& s) { return o < s.stream; });
    if (it == segments_.begin()) return stream_offset;
    --it;
    return it->file + (stream_offset - it->stream);
  }

  struct Segment {
    std::uint64_t stream, file;
  };
  bool json_;
  bool capture_;
  std::uint32_t dmin_ = kDefaultDmin;  // replaced by the DMIN of a PP reply
  std::vector<Segment> segments_;
  std::int64_t host_time_ns_ = 0;
  std::uint64_t session_ = 0;
  std::uint64_t decoded_ = 0;
  std::uint64_t errors_ = 0;
  std::uint64_t synthetic_ = 0;
};

// A .ubh recording is printed as the SCIP session it converts to (refmap-capture --from-ubh):
// the same lines as for a capture; its damaged lines go to stderr with their line numbers.
int dump_ubh(const std::string& path, bool as_json) {
  std::string error;
  const auto recording = refmap::ubh::read_ubh_file(path, &error);
  if (!recording) {
    std::cerr << "refmap-scip-dump: " << error << '\n';
    return 2;
  }
  for (const auto& issue : recording->issues)
    std::cerr << "refmap-scip-dump: " << path << ":" << issue.line << ": " << issue.message << '\n';
  if (recording->corrupt_lines > 0)
    std::cerr << "refmap-scip-dump: " << path << ": " << recording->corrupt_lines
              << " damaged line(s), " << recording->skipped_scans << " scan(s) skipped\n";
  if (recording->scans.empty()) {
    std::cerr << "refmap-scip-dump: " << path << ": no scan could be read\n";
    return 1;
  }
  refmap::ubh::ScipSession session;
  try {
    session = refmap::ubh::to_scip_session(*recording);
  } catch (const std::invalid_argument& e) {
    std::cerr << "refmap-scip-dump: " << path << ": " << e.what() << '\n';
    return 1;
  }
  // Offsets count bytes of the converted SCIP stream (the .ubh has no such bytes).
  Dumper dumper(as_json, /*capture=*/false);
  ReplyParser parser;
  for (const auto& r : session.records)
    if (r.type == RecordType::SensorBytes) parser.feed(r.payload, dumper);
  parser.feed(kEndOfReply, dumper);
  return dumper.decoded() > 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string path;
  bool as_json = false;
  po::options_description visible(
      "refmap-scip-dump FILE [--json]\n"
      "Decodes a refmap capture, a plain byte file of SCIP sensor "
      "output or a UrgBenri .ubh recording; one line per reply.\nOptions");
  visible.add_options()("help,h", "show this help")("version",
                                                    "print the version and build, then exit")(
      "json", po::bool_switch(&as_json), "one JSON object per reply (default: a short line)");
  po::options_description all;
  all.add(visible).add_options()("file", po::value(&path), "input file");
  po::positional_options_description positional;
  positional.add("file", 1);
  try {
    po::variables_map vm;
    po::store(po::command_line_parser(argc, argv).options(all).positional(positional).run(), vm);
    if (vm.count("help")) {
      std::cout << visible << '\n';
      return 0;
    }
    if (vm.count("version")) {
      std::cout << refmap::build::version_line("refmap-scip-dump") << '\n';
      return 0;
    }
    po::notify(vm);
    if (path.empty()) throw po::error("no input FILE given");
  } catch (const po::error& e) {
    std::cerr << "refmap-scip-dump: " << e.what() << "\n" << visible << '\n';
    return 2;
  }

  if (refmap::ubh::looks_like_ubh(path)) return dump_ubh(path, as_json);
  CaptureReader reader(path, /*accept_plain_bytes=*/true);
  if (reader.status() == CaptureStatus::IoError) {
    std::cerr << "refmap-scip-dump: " << reader.message() << '\n';
    return 2;
  }
  Dumper dumper(as_json, !reader.plain_bytes());
  ReplyParser parser;
  std::uint64_t session = 0;
  while (const auto record = reader.next()) {
    switch (record->type) {
      case RecordType::SessionStart:
        parser.feed(kEndOfReply, dumper);  // a reply cut off by the reconnect becomes an error
        dumper.add_synthetic_bytes(kEndOfReply.size());
        parser.reset();
        ++session;
        break;
      case RecordType::SensorBytes:
        dumper.begin_record(parser.offset(), *record, session);
        parser.feed(record->payload, dumper);
        break;
      case RecordType::HostRequest:
      case RecordType::DeviceInfo:
        break;  // the handshake replies are in the sensor bytes too
    }
  }
  parser.feed(kEndOfReply, dumper);  // report a reply cut off by the end of the input
  if (reader.status() != CaptureStatus::Complete) {
    std::cerr << "refmap-scip-dump: " << path << ": " << reader.message() << '\n';
  }
  if (dumper.decoded() == 0) {
    std::cerr << "refmap-scip-dump: " << path << ": no reply could be decoded\n";
    return 1;
  }
  return 0;
}
