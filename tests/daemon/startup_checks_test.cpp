// Issue 16: refmapd refuses, before any work starts, what would end a run badly: a server open
// to the network without a token, a host name as listen address, a directory as --config, a
// replay input without a decodable scan, an output directory it cannot write. And the outputs
// survive a full disk at the end: the previous files stay whole. Real refmapd processes.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "daemon/config.hpp"
#include "daemon/output_files.hpp"
#include "daemon/service.hpp"
#include "tests/support/child_process.hpp"

namespace refmap::daemon {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using refmap::testing::ChildProcess;
using ::testing::HasSubstr;

const std::string kRefmapd = REFMAP_BIN_DIR "/refmapd";

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class StartupChecksTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("refmap-startup-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  // refmapd with `flags`; waits for its exit. {status, output}.
  std::pair<int, std::string> run(std::vector<std::string> flags,
                                  std::optional<std::uint64_t> fsize = {}) {
    flags.insert(flags.begin(), kRefmapd);
    const fs::path log = dir_ / ("refmapd-" + std::to_string(runs_++) + ".log");
    ChildProcess child(flags, log, {}, fsize);
    const auto code = child.wait(120s);
    return {code.value_or(-1), child.log()};
  }
  static long lines(const std::string& s) { return std::count(s.begin(), s.end(), '\n'); }
  // One line, exit 2, nothing started (the simulator's "serves" line is the first work).
  void expect_refused(const std::pair<int, std::string>& result, const std::string& expected) {
    EXPECT_EQ(result.first, 2) << result.second;
    EXPECT_THAT(result.second, HasSubstr(expected));
    EXPECT_EQ(lines(result.second), 1) << result.second;
    EXPECT_THAT(result.second, ::testing::Not(HasSubstr("refmap-sim serves")));
  }

  fs::path dir_;
  int runs_ = 0;
};

TEST_F(StartupChecksTest, NetworkAddressWithoutTokenIsRefusedNamingTheKey) {
  expect_refused(run({"--mode", "sim", "--http", "0.0.0.0:0"}),
                 "http.token is empty but http.address = 0.0.0.0");
  expect_refused(run({"--mode", "sim", "--http", "[::]:0"}), "http.token");
  // The same from the file.
  const fs::path file = dir_ / "open.yaml";
  std::ofstream(file) << "mode: sim\nhttp:\n  address: 0.0.0.0\n";
  expect_refused(run({"--config", file.string()}), "(or http.allow_unauthenticated: true)");
}

TEST(ExposureTest, LoopbackTokenOrExplicitOptOutPass) {
  Config c;
  EXPECT_FALSE(exposure_problem(c));  // 127.0.0.1
  apply_override(c, "http.address", "::1");
  EXPECT_FALSE(exposure_problem(c));
  apply_override(c, "http.address", "127.0.0.2");
  EXPECT_FALSE(exposure_problem(c));
  apply_override(c, "http.address", "192.168.0.5");
  ASSERT_TRUE(exposure_problem(c));
  EXPECT_THAT(*exposure_problem(c), HasSubstr("http.token"));
  Config with_token = c;
  apply_override(with_token, "http.token", "s3cret");
  EXPECT_FALSE(exposure_problem(with_token));
  Config opted_out = c;
  apply_override(opted_out, "http.allow_unauthenticated", "true");
  EXPECT_FALSE(exposure_problem(opted_out));
  Config off = c;
  apply_override(off, "http.enabled", "false");
  EXPECT_FALSE(exposure_problem(off));
}

TEST(ExposureTest, ListenAddressMustBeALiteral) {
  Config c;
  for (const char* bad : {"localhost", "robot.local", "127.0.0.1:80", "300.1.1.1", ""}) {
    try {
      apply_override(c, "http.address", bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_THAT(e.what(), HasSubstr("http.address")) << bad;
    }
  }
}

TEST(ExposureTest, AllowedOriginsAreAListOfBareOrigins) {
  const Config c = parse_config(
      "http:\n  allowed_origins:\n    - http://dashboard.local:3000\n    - "
      "\"https://ops.example\"\n",
      "t.yaml");
  EXPECT_EQ(c.http.allowed_origins,
            (std::vector<std::string>{"http://dashboard.local:3000", "https://ops.example"}));
  const Config again = parse_config(dump_config(c), "dump");
  EXPECT_EQ(again.http.allowed_origins, c.http.allowed_origins);
  Config flow;
  apply_override(flow, "http.allowed_origins", "[http://a:1, http://b]");
  EXPECT_EQ(flow.http.allowed_origins.size(), 2u);
  for (const char* bad : {"[http://a/]", "[a.example]", "[ftp://a]", "[http://a, ]"}) {
    EXPECT_THROW(apply_override(flow, "http.allowed_origins", bad), ConfigError) << bad;
  }
  EXPECT_TRUE(Config{}.http.allowed_origins.empty());
}

TEST(ExposureTest, ReconnectCapIsConfigurationWithOneSecondDefault) {
  Config c;
  EXPECT_EQ(c.scanner.backoff_max, std::chrono::milliseconds(1000));
  apply_override(c, "scanner.reconnect_max_s", "2.5");
  EXPECT_EQ(c.scanner.backoff_max, std::chrono::milliseconds(2500));
  EXPECT_EQ(config_value(c, "scanner.reconnect_max_s"), "2.5");
  EXPECT_THROW(apply_override(c, "scanner.reconnect_max_s", "0"), ConfigError);
}

TEST_F(StartupChecksTest, HostNameAsListenAddressIsRefusedBeforeTheSimulatorStarts) {
  expect_refused(run({"--mode", "sim", "--http", "localhost:8080"}), "http.address = localhost");
}

TEST_F(StartupChecksTest, DirectoryAsConfigIsRefused) {
  expect_refused(run({"--config", dir_.string(), "--mode", "sim"}),
                 dir_.string() + ": is a directory");
}

TEST_F(StartupChecksTest, ReplayWithoutADecodableScanIsRefused) {
  expect_refused(run({"--replay", "/etc/passwd"}), "no decodable scan");
  const fs::path noise = dir_ / "noise.bin";
  {
    std::mt19937 rng(16);  // seeded: the same bytes every run
    std::ofstream out(noise, std::ios::binary);
    for (int i = 0; i < 200000; ++i) out.put(static_cast<char>(rng() & 0xff));
  }
  expect_refused(run({"--replay", noise.string()}), "no decodable scan");
  expect_refused(run({"--replay", (dir_ / "absent.cap").string()}), "no such file");
  expect_refused(run({"--replay", dir_.string()}), "not a regular file");
}

TEST_F(StartupChecksTest, UnwritableOutputDirectoryIsRefusedBeforeMapping) {
  const fs::path file = dir_ / "a-file";
  std::ofstream(file) << "x";
  expect_refused(run({"--mode", "sim", "--http", "off", "--output-dir", (file / "out").string()}),
                 "--output-dir " + (file / "out").string() + ": cannot create it");
  if (::geteuid() != 0) {  // root writes through permission bits
    const fs::path ro = dir_ / "read-only";
    fs::create_directories(ro);
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
    expect_refused(run({"--mode", "sim", "--http", "off", "--output-dir", ro.string()}),
                   "cannot write there");
    fs::permissions(ro, fs::perms::owner_all);
  }
}

TEST(OutputSetTest, AFailedFileLeavesEveryPreviousFileWhole) {
  const fs::path dir = fs::temp_directory_path() / ("refmap-outputs-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  {
    OutputSet first(dir);
    ASSERT_TRUE(first.add("a.txt", "first a\n"));
    ASSERT_TRUE(first.add("b.txt", "first b\n"));
    ASSERT_TRUE(first.commit()) << first.error();
  }
  {
    OutputSet second(dir);
    ASSERT_TRUE(second.add("a.txt", "second a\n"));
    // A name that cannot be created (its directory does not exist) fails like a full disk.
    EXPECT_FALSE(second.add("missing/b.txt", "second b\n"));
    EXPECT_THAT(second.error(), HasSubstr((dir / "missing/b.txt").string()));
    EXPECT_FALSE(second.commit());
  }
  EXPECT_EQ(read_file(dir / "a.txt"), "first a\n");
  EXPECT_EQ(read_file(dir / "b.txt"), "first b\n");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  EXPECT_EQ(names.size(), 2u) << "temporary files left behind";
  fs::remove_all(dir);
}

// A full disk while the outputs are written, made with RLIMIT_FSIZE (writes beyond it fail
// with EFBIG, as ENOSPC would): exit status 3, the message names the file, the previous
// outputs are byte for byte what the earlier run left.
TEST_F(StartupChecksTest, FullDiskDuringOutputKeepsThePreviousOutputs) {
  const fs::path out = dir_ / "out";
  const auto first =
      run({"--mode", "sim", "--http", "off", "--duration", "3", "--output-dir", out.string()});
  ASSERT_EQ(first.first, 0) << first.second;
  const std::string pgm = read_file(out / "map.pgm"), yaml = read_file(out / "map.yaml"),
                    trajectory = read_file(out / "trajectory.json"),
                    run_json = read_file(out / "run.json");
  ASSERT_GT(pgm.size(), 64u * 1024) << "the map must be larger than the limit below";

  const auto second =
      run({"--mode", "sim", "--http", "off", "--duration", "3", "--output-dir", out.string()},
          /*fsize=*/48 * 1024);
  EXPECT_EQ(second.first, kExitOutputsFailed) << second.second;
  EXPECT_THAT(second.second, HasSubstr("cannot write " + (out / "map.pgm").string()));
  EXPECT_THAT(second.second, HasSubstr("the previous files in"));
  EXPECT_THAT(second.second, ::testing::Not(HasSubstr("outputs in " + out.string())));
  EXPECT_EQ(read_file(out / "map.pgm"), pgm);
  EXPECT_EQ(read_file(out / "map.yaml"), yaml);
  EXPECT_EQ(read_file(out / "trajectory.json"), trajectory);
  EXPECT_EQ(read_file(out / "run.json"), run_json);
  for (const auto& e : fs::directory_iterator(out)) {
    EXPECT_THAT(e.path().filename().string(), ::testing::Not(HasSubstr(".tmp-"))) << "left behind";
  }
}

}  // namespace
}  // namespace refmap::daemon
