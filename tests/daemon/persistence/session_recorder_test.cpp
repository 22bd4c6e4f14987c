// Record a live client session (scripted peer over loopback TCP, with a reconnect) through
// SessionRecorder with a small rotation size; replay every file on its own and get, in
// order, the scans the live client decoded.
#include "daemon/persistence/session_recorder.hpp"

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <fstream>
#include <functional>
#include <mutex>
#include <thread>

#include "drivers/scip/capture.hpp"
#include "drivers/scip/replay_source.hpp"
#include "drivers/scip/reply_encoder.hpp"
#include "tests/daemon/persistence/persistence_support.hpp"
#include "tests/support/eventually.hpp"
#include "tests/support/scripted_peer.hpp"

namespace refmap::persistence {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using refmap::testing::ConnectionScript;
using refmap::testing::PeerOptions;
using refmap::testing::ScriptedPeer;
using testing::ScratchDir;

struct Copy {
  scip::Scan scan;
  std::uint32_t raw_stamp_ms;
};

class CopyingSink : public scip::ScanSink {
 public:
  void on_scan(const scip::TimedScan& t) override {
    std::lock_guard lock(mutex_);
    scans_.push_back({t.scan, t.raw_stamp_ms});
  }
  void on_device(const scip::DeviceInfo& d) override {
    std::lock_guard lock(mutex_);
    devices_.push_back(d);
  }
  std::vector<Copy> scans() const {
    std::lock_guard lock(mutex_);
    return scans_;
  }
  std::size_t count() const {
    std::lock_guard lock(mutex_);
    return scans_.size();
  }
  std::size_t devices() const {
    std::lock_guard lock(mutex_);
    return devices_.size();
  }

 private:
  mutable std::mutex mutex_;
  std::vector<Copy> scans_;
  std::vector<scip::DeviceInfo> devices_;
};

using refmap::testing::eventually;

// Runs a live session against a scripted peer that closes the first connection after 15
// scans, until the client has `scans` scans; returns what it decoded.
std::vector<Copy> record_live(SessionRecorder& recorder, std::size_t scans) {
  PeerOptions peer_options;
  peer_options.connections = {ConnectionScript{.close_after_scans = 15, .skip_scans = {}},
                              ConnectionScript{}};
  ScriptedPeer peer(peer_options);
  CopyingSink live;
  scip::Client client(refmap::testing::fast_client_options(peer), live, &recorder);
  std::thread runner([&] { client.run(); });
  const bool enough = eventually([&] { return live.count() >= scans; });
  client.stop();
  runner.join();
  recorder.close();
  EXPECT_TRUE(enough) << "live client got " << live.count() << " scans";
  return live.scans();
}

struct FileReplay {
  scip::ReplayReport report;
  std::vector<Copy> scans;
  std::size_t devices = 0;
};
FileReplay replay(const fs::path& file) {
  CopyingSink sink;
  FileReplay r;
  r.report = scip::ReplaySource(file, scip::ReplayOptions{}, sink).run();
  r.scans = sink.scans();
  r.devices = sink.devices();
  return r;
}

TEST(RecordOptions, Validate) {
  EXPECT_EQ((RecordOptions{}).validate(), "");
  EXPECT_NE((RecordOptions{.enabled = true, .max_file_bytes = 1000, .max_files = 8}).validate().find("record.max_file_bytes"),
            std::string::npos);
  EXPECT_NE((RecordOptions{.enabled = true, .max_file_bytes = 1u << 20, .max_files = 0}).validate().find("record.max_files"),
            std::string::npos);
  EXPECT_EQ(recordings_directory("/var/lib/refmap"), fs::path("/var/lib/refmap/recordings"));
}

TEST(SessionRecorder, RotatesBySizeAndEveryFileReplaysOnItsOwn) {
  spdlog::set_level(spdlog::level::err);
  ScratchDir dir("recorder_rotation");
  const RecordOptions options{.enabled = true, .max_file_bytes = 32u << 10, .max_files = 1000};
  SessionRecorder recorder(recordings_directory(dir.path()), options);
  EXPECT_TRUE(recorder.files().empty());  // nothing before the first byte
  const std::vector<Copy> live = record_live(recorder, 60);

  const RecorderStats stats = recorder.stats();
  EXPECT_TRUE(stats.error.empty()) << stats.error;
  EXPECT_EQ(stats.forced_splits, 0u);
  EXPECT_EQ(stats.files_deleted, 0u);
  const std::vector<fs::path> files = recorder.files();
  ASSERT_EQ(files.size(), stats.files_started);
  ASSERT_GE(files.size(), 4u) << "expected several rotations";
  std::uint64_t total = 0;

  std::vector<Copy> replayed;
  for (std::size_t i = 0; i < files.size(); ++i) {
    SCOPED_TRACE(files[i].filename().string());
    const std::uint64_t size = fs::file_size(files[i]);
    total += size;
    // A file ends at the first reply end past the limit: at most one scan reply beyond it.
    if (i + 1 < files.size()) {
      EXPECT_LT(size, options.max_file_bytes + 32'000);
    }
    const FileReplay r = replay(files[i]);
    EXPECT_TRUE(r.report.complete()) << r.report.end_message;
    EXPECT_FALSE(r.report.plain_bytes);
    EXPECT_GE(r.report.sessions, 1u);  // each file starts a session...
    EXPECT_GE(r.devices, 1u);          // ... and knows the device
    // Cut at reply ends: nothing to resynchronise (the last file may end inside a reply cut
    // by stop()).
    // Every file holds scans: streamed ones, or (the last, or more than one when the client was
    // slow to stop) scans read in flight after the stop's QT, which a replay drops as the
    // client did.
    if (i + 1 < files.size()) {
      EXPECT_EQ(r.report.parse_errors, 0u);
      EXPECT_GT(r.scans.size() + r.report.scans_after_quit, 0u);
    }
    replayed.insert(replayed.end(), r.scans.begin(), r.scans.end());
  }
  EXPECT_EQ(total, stats.bytes_written);
  // The files together hold exactly the live session's scans, in order.
  ASSERT_GE(replayed.size(), live.size());
  EXPECT_LE(replayed.size(), live.size() + 1);  // a scan that arrived while stopping
  for (std::size_t i = 0; i < live.size(); ++i) {
    SCOPED_TRACE("scan " + std::to_string(i));
    EXPECT_EQ(replayed[i].scan.echo, live[i].scan.echo);
    EXPECT_EQ(replayed[i].scan.timestamp_ms, live[i].scan.timestamp_ms);
    EXPECT_EQ(replayed[i].scan.steps, live[i].scan.steps);
    EXPECT_EQ(replayed[i].raw_stamp_ms, live[i].raw_stamp_ms);
  }
}

TEST(SessionRecorder, KeepsAtMostMaxFilesDeletingTheOldest) {
  spdlog::set_level(spdlog::level::err);
  ScratchDir dir("recorder_prune");
  const fs::path recordings = recordings_directory(dir.path());
  // A file of an earlier run, older than anything this recorder writes, and a stranger.
  fs::create_directories(recordings);
  { std::ofstream(recordings / "session-20000101T000000Z-0000.refcap") << "old"; }
  { std::ofstream(recordings / "notes.txt") << "keep me"; }
  const RecordOptions options{.enabled = true, .max_file_bytes = 16u << 10, .max_files = 3};
  SessionRecorder recorder(recordings, options);
  const std::vector<Copy> live = record_live(recorder, 40);

  const RecorderStats stats = recorder.stats();
  ASSERT_GT(stats.files_started, 3u);
  const std::vector<fs::path> files = recorder.files();
  ASSERT_EQ(files.size(), 3u);
  EXPECT_EQ(stats.files_deleted, stats.files_started + 1 - 3);
  EXPECT_FALSE(fs::exists(recordings / "session-20000101T000000Z-0000.refcap"));
  EXPECT_TRUE(fs::exists(recordings / "notes.txt"));
  // The newest three are kept: the last of them ends the session.
  // A slow client may leave all three holding only scans in flight after the stop's QT.
  std::vector<Copy> replayed;
  std::uint64_t after_quit = 0;
  for (const fs::path& f : files) {
    const FileReplay r = replay(f);
    EXPECT_TRUE(r.report.complete()) << r.report.end_message;
    replayed.insert(replayed.end(), r.scans.begin(), r.scans.end());
    after_quit += r.report.scans_after_quit;
  }
  ASSERT_GT(replayed.size() + after_quit, 0u);
  ASSERT_LE(replayed.size(), live.size() + 1);
  // They are the tail of the live scans (plus, perhaps, a scan that arrived while stopping).
  std::size_t n = replayed.size();
  if (n > 0 && replayed.back().scan.steps != live.back().scan.steps) --n;
  ASSERT_LE(n, live.size());
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(replayed[i].scan.steps, live[live.size() - n + i].scan.steps) << i;
  }
}

// An NE scan reply of 100 steps stamped `stamp`, ranges following from it.
std::string scan_reply(std::uint32_t stamp) {
  scip::MeasurementRequest request;
  request.kind = scip::Measurement::NE;
  request.start_step = 0;
  request.end_step = 99;
  std::vector<scip::StepEchoes> steps(100);
  for (std::size_t i = 0; i < steps.size(); ++i) {
    steps[i].count = 1;
    steps[i].echo[0] = scip::Echo{static_cast<std::uint32_t>(1000 + i + stamp % 100), 500};
  }
  std::string out, scratch;
  scip::append_scan_reply(out, scip::echo_text(request), "99", stamp, scip::traits(request.kind),
                          steps, scratch);
  return out;
}

std::vector<std::uint32_t> stamps(const FileReplay& r) {
  std::vector<std::uint32_t> out;
  for (const Copy& c : r.scans) out.push_back(c.raw_stamp_ms);
  return out;
}

// The client quits with QT and drops the scans it reads until QT's reply
// (drivers/scip/client_link.cpp). A file that starts among them must drop them on replay too:
// the rotation comes between two such scans here, written as the client's tap would.
TEST(SessionRecorder, AFileStartedAfterTheQuitRepeatsIt) {
  ScratchDir dir("recorder_quit");
  const RecordOptions options{.enabled = true, .max_file_bytes = 16u << 10, .max_files = 100};
  SessionRecorder recorder(recordings_directory(dir.path()), options);
  constexpr std::int64_t kMs = 1'000'000;
  std::int64_t t = kMs;
  recorder.on_connected(t);
  recorder.on_bytes(scip::Direction::ToSensor, t += kMs, "NE0000009901000\n");
  std::vector<std::uint32_t> live;
  std::uint32_t stamp = 100;
  // Up to the limit in one file: a file is cut only in a chunk that starts past it.
  while (recorder.stats().bytes_written < options.max_file_bytes) {
    recorder.on_bytes(scip::Direction::FromSensor, t += 25 * kMs, scan_reply(stamp));
    live.push_back(stamp);
    stamp += 25;
  }
  ASSERT_EQ(recorder.stats().files_started, 1u);
  recorder.on_bytes(scip::Direction::ToSensor, t += kMs, "QT\n");
  std::string quit_reply;
  scip::append_status_reply(quit_reply, "QT", "00");
  // Two scans in flight, then QT's reply: the file is cut after the first of them.
  recorder.on_bytes(scip::Direction::FromSensor, t += kMs,
                    scan_reply(stamp) + scan_reply(stamp + 25) + quit_reply);
  stamp += 50;
  // Streaming again: delivered.
  recorder.on_bytes(scip::Direction::ToSensor, t += kMs, "NE0000009901000\n");
  recorder.on_bytes(scip::Direction::FromSensor, t += 25 * kMs, scan_reply(stamp));
  live.push_back(stamp);
  recorder.close();

  const std::vector<fs::path> files = recorder.files();
  ASSERT_EQ(files.size(), 2u);
  const FileReplay first = replay(files[0]);
  const FileReplay second = replay(files[1]);
  EXPECT_EQ(first.report.scans_after_quit, 1u);
  EXPECT_EQ(second.report.scans_after_quit, 1u);
  EXPECT_EQ(second.report.parse_errors, 0u);
  std::vector<std::uint32_t> replayed = stamps(first);
  const std::vector<std::uint32_t> tail = stamps(second);
  EXPECT_EQ(tail, (std::vector<std::uint32_t>{live.back()}));
  replayed.insert(replayed.end(), tail.begin(), tail.end());
  EXPECT_EQ(replayed, live);
}

TEST(SessionRecorder, AnUnwritableDirectoryThrowsAtConstruction) {
  ScratchDir dir("recorder_unwritable");
  { std::ofstream(dir.path() / "file") << "x"; }
  EXPECT_THROW(SessionRecorder(dir.path() / "file" / "recordings", RecordOptions{}), std::runtime_error);
}

}  // namespace
}  // namespace refmap::persistence
