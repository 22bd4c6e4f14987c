#include "tools/capture/refcap_to_mcap.hpp"

#include <unistd.h>

#include <memory>

#include "daemon/http/foxglove_messages.hpp"
#include "daemon/http/mcap_recorder.hpp"
#include "drivers/scip/replay_source.hpp"
#include "pipeline/masked_scan.hpp"
#include "pipeline/prefilter2d.hpp"
#include "pipeline/scan_conversion.hpp"
#include "version/build_info.hpp"

namespace refmap::capture {

namespace {

namespace fg = daemon::http::foxglove;

// Every echo the sensor reported (error codes are no echo), unfiltered: what refmapd's scan
// channels show of a scan, without the Pre-Filter's labels.
void mask_every_echo(const pipeline::LaserScan& scan, pipeline::MaskedScan& out) {
  pipeline::copy_scan_header(scan, out);
  for (int b = 0; b < out.beam_count; ++b) {
    const auto beam = static_cast<std::size_t>(b);
    out.echo_count[beam] = scan.echo_count[beam];
    for (std::uint8_t k = 0; k < scan.echo_count[beam]; ++k) {
      const pipeline::EchoReturn& e = scan.echoes[beam][k];
      out.echoes[beam][k] =
          pipeline::MaskedEcho{e.range_m, e.intensity, pipeline::EchoLabel::kValid, k};
    }
  }
}

class ScanWriter final : public scip::ScanSink {
 public:
  using AfterScan = std::function<void(std::uint64_t scans)>;
  ScanWriter(fg::McapRecorder& recorder, AfterScan after_scan)
      : recorder_(recorder), after_scan_(std::move(after_scan)) {}

  // The sensor's parameters (PP) as the pipeline takes them (pipeline2d.cpp).
  void on_device(const scip::DeviceInfo& device) override {
    if (device.params.angular_resolution > 0)
      geometry_.angular_resolution = device.params.angular_resolution;
    if (device.params.front_step > 0) geometry_.front_step = device.params.front_step;
    if (device.params.dmin_mm > 0)
      geometry_.dmin_mm = static_cast<std::uint32_t>(device.params.dmin_mm);
    if (device.params.scan_rpm > 0) geometry_.scan_period_s = 60.0 / device.params.scan_rpm;
  }

  void on_scan(const scip::TimedScan& timed) override {
    pipeline::to_laser_scan(timed.scan, geometry_, scans_, timed.host_time_ns, timed.sensor_time_ms,
                            *laser_);
    mask_every_echo(*laser_, *masked_);
    const std::int64_t t = timed.host_time_ns;
    if (scans_ == 0) recorder_.write(fg::Channel::kTransforms, t, fg::laser_transform_message(t));
    for (int echo = 0; echo < fg::kScanEchoChannels; ++echo) {
      recorder_.write(fg::scan_channel(echo), t, fg::laser_scan_message(*masked_, echo, t));
    }
    ++scans_;
    if (after_scan_) after_scan_(scans_);
  }

  std::uint64_t scans() const { return scans_; }

 private:
  fg::McapRecorder& recorder_;
  AfterScan after_scan_;
  pipeline::SensorGeometry geometry_;
  // Large (every beam's echoes): once, on the heap.
  std::unique_ptr<pipeline::LaserScan> laser_ = std::make_unique<pipeline::LaserScan>();
  std::unique_ptr<pipeline::MaskedScan> masked_ = std::make_unique<pipeline::MaskedScan>();
  std::uint64_t scans_ = 0;
};

}  // namespace

McapConversion refcap_to_mcap(
    const std::filesystem::path& capture, const std::filesystem::path& mcap,
    const std::function<void(std::uint64_t bytes, std::uint64_t scans)>& after_scan) {
  McapConversion result;
  // Written beside the target and renamed over it when complete: an existing file is replaced
  // whole or not at all.
  const std::filesystem::path temp =
      mcap.parent_path() / ("." + mcap.filename().string() + ".tmp-" + std::to_string(::getpid()));
  const std::string library = build::version_line("refmap-capture");
  fg::McapRecorder recorder(temp, /*with_3d=*/false, library);
  if (!recorder.error().empty()) {
    result.error = recorder.error();
    return result;
  }
  const scip::ReplaySource* reading = nullptr;  // set below: the writer reports its offset
  ScanWriter writer(recorder, [&](std::uint64_t scans) {
    if (after_scan && reading != nullptr) after_scan(reading->bytes_read(), scans);
  });
  scip::ReplaySource replay(capture, scip::ReplayOptions{}, writer);
  reading = &replay;
  const scip::ReplayReport report = replay.run();
  result.scans = writer.scans();
  result.parse_errors = report.parse_errors;
  if (!report.complete()) result.damage = report.end_message;
  result.messages = recorder.messages();
  result.error = recorder.close();
  if (result.error.empty() && result.scans == 0) {
    result.error = capture.string() + ": no decodable scan (" +
                   std::to_string(report.parse_errors) + " parse errors" +
                   (result.damage.empty() ? "" : "; " + result.damage) + ")";
  }
  std::error_code ec;
  if (result.error.empty()) {
    std::filesystem::rename(temp, mcap, ec);
    if (ec)
      result.error =
          "cannot rename " + temp.string() + " to " + mcap.string() + ": " + ec.message();
  }
  if (!result.error.empty()) std::filesystem::remove(temp, ec);
  return result;
}

}  // namespace refmap::capture
