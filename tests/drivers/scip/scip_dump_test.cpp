// Runs the built refmap-scip-dump on real and damaged inputs and checks its JSON.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "drivers/scip/capture.hpp"
#include "drivers/scip/reply_encoder.hpp"
#include "tests/support/shared_data.hpp"

namespace refmap::scip {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct DumpResult {
  int exit_code = -1;
  std::vector<json> replies;  // stdout, one object a line
  std::string out, err;
};

fs::path dump_binary() { return fs::path(REFMAP_BIN_DIR) / "refmap-scip-dump"; }

DumpResult run_dump(const fs::path& input, const std::string& flags = "--json") {
  DumpResult run;
  const fs::path err_file =
      fs::temp_directory_path() / ("refmap_scip_dump_err_" + std::to_string(::getpid()) + ".txt");
  const std::string cmd = "'" + dump_binary().string() + "' " + flags + " '" + input.string() +
                          "' 2>'" + err_file.string() + "'";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return run;
  char buf[65536];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) run.out.append(buf, n);
  const int status = ::pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.err = refmap::testing::read_file(err_file);
  fs::remove(err_file);
  if (flags.find("--json") != std::string::npos) {
    std::istringstream lines(run.out);
    for (std::string line; std::getline(lines, line);) run.replies.push_back(json::parse(line));
  }
  return run;
}

std::vector<json> with_command(const DumpResult& run, const std::string& prefix) {
  std::vector<json> out;
  for (const auto& r : run.replies)
    if (r["command"].get<std::string>().rfind(prefix, 0) == 0) out.push_back(r);
  return out;
}

class ScipDumpTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(dump_binary())) GTEST_SKIP() << dump_binary() << " not built";
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("refmap_dump_test_" + std::to_string(::getpid()) + "_" + info->name());
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  fs::path write(const std::string& name, const std::string& bytes) {
    const auto p = dir_ / name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  fs::path dir_;
};

TEST_F(ScipDumpTest, UtmSessionDecodes) {
  REFMAP_REQUIRE_SHARED("captures/utm-30lx-session.raw");
  const DumpResult run = run_dump(refmap::testing::shared_path("captures/utm-30lx-session.raw"));
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(run.err.empty()) << run.err;
  ASSERT_EQ(run.replies.size(), 11u);

  const auto vv = with_command(run, "VV");
  ASSERT_EQ(vv.size(), 3u);
  EXPECT_EQ(vv[0]["status"], "00");
  EXPECT_EQ(vv[0]["offset"], 0);
  EXPECT_EQ(vv[0]["fields"]["VEND"], "Hokuyo Automatic Co.,Ltd.");
  EXPECT_EQ(vv[0]["fields"]["PROD"], "SOKUIKI Sensor TOP-URG UTM-30LX");
  EXPECT_EQ(vv[0]["fields"]["FIRM"], "P.1.05(17/Apr./2009)");
  EXPECT_EQ(vv[0]["fields"]["PROT"], "SCIP 2.0");
  EXPECT_EQ(vv[0]["fields"]["SERI"], "00903971");
  EXPECT_EQ(with_command(run, "PP")[0]["fields"]["DMIN"], "23");

  const auto bm = with_command(run, "BM");
  ASSERT_EQ(bm.size(), 1u);
  EXPECT_EQ(bm[0]["status"], "02");
  EXPECT_EQ(bm[0]["status_message"], "laser already on");
  const auto cr = with_command(run, "CR00");
  ASSERT_EQ(cr.size(), 1u);
  EXPECT_EQ(cr[0]["status"], "04");

  const auto me = with_command(run, "ME");
  ASSERT_EQ(me.size(), 2u);
  EXPECT_EQ(me[0]["command"], "ME0000108001101");
  EXPECT_EQ(me[0]["status"], "00");
  EXPECT_FALSE(me[0].contains("ranges_mm"));
  const json& scan = me[1];
  EXPECT_EQ(scan["status"], "99");
  EXPECT_EQ(scan["first_step"], 0);
  EXPECT_EQ(scan["cluster"], 1);
  EXPECT_EQ(scan["remaining_scans"], 0);
  EXPECT_TRUE(scan["timestamp_ms"].is_number_unsigned());
  ASSERT_EQ(scan["ranges_mm"].size(), 1081u);
  ASSERT_EQ(scan["intensities"].size(), 1081u);
  for (std::size_t i = 0; i < 1081; ++i) {
    ASSERT_EQ(scan["ranges_mm"][i].size(), 1u) << i;  // ME: one echo a step
    ASSERT_EQ(scan["intensities"][i].size(), 1u) << i;
    const json& r = scan["ranges_mm"][i][0];
    EXPECT_TRUE(r.is_null() || (r.get<int>() >= 23 && r.get<int>() <= 60000)) << i;
  }
  EXPECT_TRUE(scan["errors"].is_array());
}

TEST_F(ScipDumpTest, UxmSessionDecodesTimeQueriesAndGd) {
  REFMAP_REQUIRE_SHARED("captures/uxm-30lx-e-session.raw");
  const DumpResult run = run_dump(refmap::testing::shared_path("captures/uxm-30lx-e-session.raw"));
  EXPECT_EQ(run.exit_code, 0) << run.err;
  const auto tm1 = with_command(run, "TM1");
  ASSERT_EQ(tm1.size(), 10u);
  std::uint64_t last = 0;
  for (const auto& t : tm1) {
    EXPECT_EQ(t["status"], "00");
    const auto ms = t["timestamp_ms"].get<std::uint64_t>();
    EXPECT_GE(ms, last);  // a clock read ten times in a row does not run backwards
    last = ms;
  }
  ASSERT_EQ(with_command(run, "TM0").size(), 1u);
  ASSERT_EQ(with_command(run, "TM2").size(), 1u);
  const auto gd = with_command(run, "GD");
  ASSERT_EQ(gd.size(), 1u);
  EXPECT_EQ(gd[0]["command"], "GD0000076001");
  EXPECT_EQ(gd[0]["status"], "00");
  EXPECT_EQ(gd[0]["ranges_mm"].size(), 761u);
  EXPECT_FALSE(gd[0].contains("intensities"));  // GD sends distances only
  EXPECT_EQ(gd[0]["dmin_mm"], 100);             // the UXM's PP says DMIN 100
}

TEST_F(ScipDumpTest, ErrorCodesAreReportedNotRanges) {
  MeasurementRequest request;
  request.kind = Measurement::HE;
  request.start_step = 10;
  request.end_step = 13;
  std::vector<StepEchoes> steps(4);
  steps[0].count = 1;
  steps[0].echo[0] = {1500, 700};
  steps[1].count = 1;
  steps[1].echo[0] = {1, 0};  // no object
  steps[2].count = 2;
  steps[2].echo[0] = {2000, 800};
  steps[2].echo[1] = {3, 0};  // measurement error on the second echo
  steps[3].count = 1;
  steps[3].echo[0] = {22, 0};  // just below DMIN
  std::string bytes, scratch;
  append_scan_reply(bytes, echo_text(request), "00", 1234, traits(request.kind), steps, scratch);
  const DumpResult run = run_dump(write("codes.raw", bytes));
  EXPECT_EQ(run.exit_code, 0) << run.err;
  ASSERT_EQ(run.replies.size(), 1u);
  const json& scan = run.replies[0];
  EXPECT_EQ(scan["timestamp_ms"], 1234);
  EXPECT_EQ(scan["first_step"], 10);
  EXPECT_EQ(scan["ranges_mm"], json::parse("[[1500],[null],[2000,null],[null]]"));
  EXPECT_EQ(scan["intensities"], json::parse("[[700],[0],[800,0],[0]]"));
  ASSERT_EQ(scan["errors"].size(), 3u);
  EXPECT_EQ(scan["errors"][0], json::parse(R"({"step":11,"index":1,"echo":1,"code":1,
                                               "meaning":"no object in the range"})"));
  EXPECT_EQ(scan["errors"][1]["step"], 12);
  EXPECT_EQ(scan["errors"][1]["echo"], 2);
  EXPECT_EQ(scan["errors"][1]["code"], 3);
  EXPECT_EQ(scan["errors"][2]["code"], 22);
  EXPECT_EQ(scan["errors"][2]["meaning"], "unknown error code");
}

TEST_F(ScipDumpTest, GarbageFailsWithAnOffset) {
  const DumpResult run =
      run_dump(write("garbage.bin", "this is\nnot a sensor\n\n\x01\x02\x03 talking\n\n"));
  EXPECT_NE(run.exit_code, 0);
  EXPECT_TRUE(run.replies.empty());
  EXPECT_NE(run.err.find("offset 0"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("offset 22"), std::string::npos) << run.err;
}

TEST_F(ScipDumpTest, MissingFileFails) {
  const DumpResult run = run_dump(dir_ / "missing.raw");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("missing.raw"), std::string::npos) << run.err;
}

TEST_F(ScipDumpTest, CaptureFileDecodesLikeItsBytesAndReportsDamage) {
  REFMAP_REQUIRE_SHARED("captures/utm-30lx-session.raw");
  const auto raw_path = refmap::testing::shared_path("captures/utm-30lx-session.raw");
  const std::string raw = refmap::testing::read_file(raw_path);
  const auto cap = dir_ / "session.refcap";
  {
    CaptureWriter w(cap);
    w.on_connected(1);
    for (std::size_t pos = 0; pos < raw.size(); pos += 500)
      w.on_bytes(Direction::FromSensor, static_cast<std::int64_t>(pos), raw.substr(pos, 500));
  }
  const DumpResult plain = run_dump(raw_path);
  const DumpResult captured = run_dump(cap);
  EXPECT_EQ(captured.exit_code, 0) << captured.err;
  ASSERT_EQ(captured.replies.size(), plain.replies.size());
  for (std::size_t i = 0; i < plain.replies.size(); ++i) {
    json c = captured.replies[i];
    EXPECT_EQ(c["session"], 1);
    // The reply's bytes sit in the file after the header and the record headers before it.
    const auto offset = c["offset"].get<std::uint64_t>();
    EXPECT_EQ(c["file_offset"], kCaptureHeaderSize + kRecordOverhead * (1 + offset / 500) +
                                    kRecordHeaderSize + offset);
    c.erase("file_offset");
    c.erase("host_time_ns");
    c.erase("session");
    EXPECT_EQ(c, plain.replies[i]) << i;
  }

  // Cut inside the last record: everything before it decodes, the damage is on stderr.
  const std::string bytes = refmap::testing::read_file(cap);
  const auto cut = write("cut.refcap", bytes.substr(0, bytes.size() - 100));
  const DumpResult damaged = run_dump(cut);
  EXPECT_EQ(damaged.exit_code, 0);
  EXPECT_EQ(damaged.replies.size(), plain.replies.size() - 1);  // the scan was in the last record
  EXPECT_NE(damaged.err.find("truncated"), std::string::npos) << damaged.err;
}

TEST_F(ScipDumpTest, HumanReadableLines) {
  REFMAP_REQUIRE_SHARED("captures/utm-30lx-session.raw");
  const DumpResult run =
      run_dump(refmap::testing::shared_path("captures/utm-30lx-session.raw"), "");
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_NE(run.out.find("offset 599: BM 02 (laser already on)"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("1081 steps"), std::string::npos) << run.out;
}

}  // namespace
}  // namespace refmap::scip
