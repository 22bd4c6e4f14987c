#include "daemon/scan_source.hpp"

namespace refmap::daemon {


ScannerSource::ScannerSource(scip::ClientOptions options, scip::ScanSink& sink, scip::WireTap* tap)
    : input_(options.host + ":" + std::to_string(options.port)), client_(std::move(options), sink, tap) {}

std::string ScannerSource::link() const { return std::string(scip::to_string(client_.counters().link.load())); }

SourceCounters ScannerSource::counters() const {
  const scip::ClientCounters& c = client_.counters();
  SourceCounters s;
  s.scans = c.scans.load();
  s.bytes = c.bytes.load();
  s.check_errors = c.check_errors.load();
  s.resyncs = c.resyncs.load();
  s.skipped_blocks = c.skipped_blocks.load();
  s.parse_errors = c.parse_errors.load();
  s.reconnects = c.reconnects.load();
  s.stalls = c.stalls.load();
  s.connect_failures = c.connect_failures.load();
  s.handshake_failures = c.handshake_failures.load();
  s.dropped_scans = c.dropped_scans.load();
  s.rejected_scans = c.rejected_scans.load();
  s.error_status = c.error_status.load();
  s.time_synchronised = c.time_synchronised.load();
  s.clock_offset_ms = static_cast<double>(c.clock_offset_ns.load()) * 1e-6;
  s.drift_ppm = c.drift_ppm.load();
  return s;
}

ReplayScanSource::ReplayScanSource(std::filesystem::path file, scip::ReplayOptions options,
                                   scip::ScanSink& sink)
    : file_(file), counting_(sink), replay_(std::move(file), options, counting_) {}

void ReplayScanSource::run() {
  running_ = true;
  report_ = replay_.run();
  parse_errors_ = report_.parse_errors;
  running_ = false;
  ended_ = true;
}

std::string ReplayScanSource::link() const {
  if (running_) return "replaying";
  return ended_ ? "ended" : "starting";
}

SourceCounters ReplayScanSource::counters() const {
  SourceCounters s;
  s.scans = counting_.scans();
  s.parse_errors = parse_errors_.load();
  return s;
}

SimSource::SimSource(const SimLaunch& launch, scip::ClientOptions options, scip::ScanSink& sink,
                     scip::WireTap* tap)
    : scene_(launch.scene), process_(launch) {
  options.host = "127.0.0.1";
  options.port = process_.port();
  scanner_ = std::make_unique<ScannerSource>(std::move(options), sink, tap);
}

namespace {

// Stops the replay at its first scan.
class FirstScan final : public scip::ScanSink {
 public:
  void attach(scip::ReplaySource& replay) { replay_ = &replay; }
  void on_scan(const scip::TimedScan&) override {
    seen_ = true;
    replay_->stop();
  }
  bool seen() const { return seen_; }

 private:
  scip::ReplaySource* replay_ = nullptr;
  bool seen_ = false;
};

}  // namespace

std::string check_replay_input(const std::filesystem::path& file) {
  std::error_code ec;
  const auto status = std::filesystem::status(file, ec);
  if (!std::filesystem::exists(status)) return "--replay " + file.string() + ": no such file";
  if (!std::filesystem::is_regular_file(status)) return "--replay " + file.string() + ": not a regular file";
  FirstScan first;
  scip::ReplaySource replay(file, scip::ReplayOptions{}, first);
  first.attach(replay);
  const scip::ReplayReport report = replay.run();
  if (first.seen()) return {};
  std::string why = std::to_string(report.parse_errors) + " parse errors";
  if (!report.complete() && !report.end_message.empty()) why += "; " + report.end_message;
  return "--replay " + file.string() + ": no decodable scan in the file (" + why + ")";
}

}  // namespace refmap::daemon

