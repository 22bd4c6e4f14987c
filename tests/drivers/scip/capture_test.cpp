// Round trip and damage handling of capture files (docs/capture-format.md).
#include "drivers/scip/capture.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <boost/crc.hpp>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "drivers/scip/reply_encoder.hpp"
#include "tests/support/shared_data.hpp"

namespace refmap::scip {
namespace {

namespace fs = std::filesystem;

// A scratch directory per test, removed at the end.
class CaptureTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("refmap_capture_test_" + std::to_string(::getpid()) + "_" + info->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path file(const std::string& name) const { return dir_ / name; }

  static void write_bytes(const fs::path& p, const std::string& bytes) {
    std::ofstream(p, std::ios::binary) << bytes;
  }

  fs::path dir_;
};

struct Expected {
  RecordType type;
  std::int64_t time;
  std::string payload;
};

std::vector<Expected> sample_records() {
  return {
      {RecordType::SessionStart, 1000, ""},
      {RecordType::HostRequest, 2000, "VV\n"},
      {RecordType::SensorBytes, 3000, "VV\n00P\n"},
      {RecordType::SensorBytes, 3500, std::string(1, '\0') + "binary\xff\x80 bytes"},
      {RecordType::DeviceInfo, 4000, encode_device_payload("VV\n00P\n\n", "PP\n", "")},
      {RecordType::SensorBytes, -5, "negative times are kept"},
      {RecordType::SensorBytes, 9000, std::string(3000, 'x')},
      {RecordType::HostRequest, 9100, std::string(150, 'y')},  // short: every cut is tried
  };
}

// Writes sample_records(); returns the file offset of each record.
std::vector<std::uint64_t> write_sample(const fs::path& p) {
  std::vector<std::uint64_t> offsets;
  CaptureWriter writer(p);
  for (const auto& r : sample_records()) {
    offsets.push_back(writer.bytes_written());
    writer.write_record(r.type, r.time, r.payload);
  }
  writer.close();
  EXPECT_TRUE(writer.good()) << writer.error();
  return offsets;
}

std::vector<Expected> read_all(CaptureReader& reader) {
  std::vector<Expected> out;
  while (auto r = reader.next()) out.push_back({r->type, r->host_time_ns, std::string(r->payload)});
  return out;
}

void expect_prefix(const std::vector<Expected>& got, std::size_t n) {
  const auto want = sample_records();
  ASSERT_EQ(got.size(), n);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(got[i].type, want[i].type) << "record " << i;
    EXPECT_EQ(got[i].time, want[i].time) << "record " << i;
    EXPECT_EQ(got[i].payload, want[i].payload) << "record " << i;
  }
}

TEST_F(CaptureTest, RoundTripKeepsTypesTimesAndPayloads) {
  const auto p = file("a.refcap");
  const auto offsets = write_sample(p);
  CaptureReader reader(p);
  ASSERT_EQ(reader.status(), CaptureStatus::Reading) << reader.message();
  EXPECT_EQ(reader.header().version, kCaptureVersion);
  EXPECT_GT(reader.header().created_unix_ns, 1'600'000'000'000'000'000);  // after 2020

  std::size_t i = 0;
  const auto want = sample_records();
  while (auto r = reader.next()) {
    ASSERT_LT(i, want.size());
    EXPECT_EQ(r->type, want[i].type);
    EXPECT_EQ(r->host_time_ns, want[i].time);
    EXPECT_EQ(std::string(r->payload), want[i].payload);
    EXPECT_EQ(r->index, i);
    EXPECT_EQ(r->offset, offsets[i]);
    EXPECT_EQ(r->payload_offset, offsets[i] + kRecordHeaderSize);
    ++i;
  }
  EXPECT_EQ(i, want.size());
  EXPECT_EQ(reader.status(), CaptureStatus::Complete);
  EXPECT_TRUE(reader.message().empty());
  EXPECT_EQ(reader.offset(), fs::file_size(p));
  EXPECT_EQ(reader.records_read(), want.size());
}

TEST_F(CaptureTest, BytesWrittenMatchesTheFileAfterFlush) {
  const auto p = file("b.refcap");
  CaptureWriter writer(p);
  EXPECT_EQ(writer.bytes_written(), kCaptureHeaderSize);
  writer.on_bytes(Direction::FromSensor, 1, "abc");
  writer.flush();
  EXPECT_EQ(writer.bytes_written(), kCaptureHeaderSize + kRecordOverhead + 3);
  EXPECT_EQ(fs::file_size(p), writer.bytes_written());
}

TEST_F(CaptureTest, WireTapCallbacksBecomeRecords) {
  const auto p = file("tap.refcap");
  std::string vv = "VV\n00P\n", pp = "PP\n00P\n", ii = "II\n00P\n";
  append_key_value(vv, "VEND", "Hokuyo");
  append_key_value(vv, "SERI", "H123");
  append_key_value(pp, "DMIN", "23");
  append_key_value(pp, "DMAX", "60000");
  append_key_value(ii, "LASR", "ON");
  vv += '\n';
  pp += '\n';
  ii += '\n';
  {
    CaptureWriter writer(p);
    WireTap& tap = writer;
    tap.on_connected(10);
    tap.on_bytes(Direction::ToSensor, 11, "VV\n");
    tap.on_bytes(Direction::FromSensor, 12, vv);
    tap.on_bytes(Direction::FromSensor, 13, "");  // nothing to record
    DeviceInfo device;
    device.vv_reply = vv;
    device.pp_reply = pp;
    device.ii_reply = ii;
    tap.on_device(device);
  }  // the destructor closes
  CaptureReader reader(p);
  auto r = reader.next();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->type, RecordType::SessionStart);
  EXPECT_EQ(r->host_time_ns, 10);
  r = reader.next();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->type, RecordType::HostRequest);
  EXPECT_EQ(r->payload, "VV\n");
  r = reader.next();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->type, RecordType::SensorBytes);
  EXPECT_EQ(r->payload, vv);
  r = reader.next();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->type, RecordType::DeviceInfo);
  EXPECT_EQ(r->host_time_ns, 12);  // the time of the latest record
  const auto replies = decode_device_payload(r->payload);
  ASSERT_TRUE(replies);
  EXPECT_EQ(replies->vv, vv);
  EXPECT_EQ(replies->pp, pp);
  EXPECT_EQ(replies->ii, ii);
  const DeviceInfo info = device_info_from_replies(*replies);
  EXPECT_EQ(info.version.vendor, "Hokuyo");
  EXPECT_EQ(info.version.serial, "H123");
  EXPECT_EQ(info.params.dmin_mm, 23);
  EXPECT_EQ(info.params.dmax_mm, 60000);
  EXPECT_EQ(info.state.laser, "ON");
  EXPECT_EQ(info.vv_reply, vv);
  EXPECT_FALSE(reader.next());
  EXPECT_EQ(reader.status(), CaptureStatus::Complete);
}

TEST_F(CaptureTest, LargePayloadsAreSplitIntoRecords) {
  const auto p = file("big.refcap");
  const std::string big(kMaxRecordPayload * 2 + 7, 'q');
  {
    CaptureWriter writer(p);
    writer.write_record(RecordType::SensorBytes, 5, big);
  }
  CaptureReader reader(p);
  std::string joined;
  int records = 0;
  while (auto r = reader.next()) {
    EXPECT_LE(r->payload.size(), kMaxRecordPayload);
    joined.append(r->payload);
    ++records;
  }
  EXPECT_EQ(records, 3);
  EXPECT_EQ(joined, big);
  EXPECT_EQ(reader.status(), CaptureStatus::Complete);
}

TEST_F(CaptureTest, DevicePayloadRejectsDamage) {
  const std::string good = encode_device_payload("a", "bc", "def");
  EXPECT_TRUE(decode_device_payload(good));
  EXPECT_FALSE(decode_device_payload(good.substr(0, good.size() - 1)));
  EXPECT_FALSE(decode_device_payload(good + "x"));
  EXPECT_FALSE(decode_device_payload(""));
}

TEST_F(CaptureTest, TruncationAtEveryByteOfTheLastRecordIsReported) {
  const auto p = file("full.refcap");
  const auto offsets = write_sample(p);
  const std::string bytes = refmap::testing::read_file(p);
  const std::size_t last = offsets.back();
  const std::size_t n = sample_records().size();
  for (std::size_t cut = last + 1; cut < bytes.size(); ++cut) {
    SCOPED_TRACE("cut at " + std::to_string(cut));
    const auto t = file("cut.refcap");
    write_bytes(t, bytes.substr(0, cut));
    CaptureReader reader(t);
    expect_prefix(read_all(reader), n - 1);
    EXPECT_EQ(reader.status(), CaptureStatus::Truncated);
    EXPECT_EQ(reader.offset(), last);
    EXPECT_NE(reader.message().find("offset " + std::to_string(last)), std::string::npos)
        << reader.message();
  }
}

TEST_F(CaptureTest, TruncationInsideEarlierRecordsStopsAtTheirStart) {
  const auto p = file("full.refcap");
  const auto offsets = write_sample(p);
  const std::string bytes = refmap::testing::read_file(p);
  for (std::size_t k = 0; k < offsets.size(); ++k) {
    // At the boundary the file is shorter but complete; one byte later it is truncated.
    for (std::size_t extra :
         {std::size_t{0}, std::size_t{1}, kRecordHeaderSize, kRecordHeaderSize + 1}) {
      const std::size_t cut = offsets[k] + extra;
      if (cut >= bytes.size() || (k + 1 < offsets.size() && cut >= offsets[k + 1])) continue;
      SCOPED_TRACE("record " + std::to_string(k) + " cut at " + std::to_string(cut));
      const auto t = file("cut.refcap");
      write_bytes(t, bytes.substr(0, cut));
      CaptureReader reader(t);
      expect_prefix(read_all(reader), k);
      EXPECT_EQ(reader.status(), extra == 0 ? CaptureStatus::Complete : CaptureStatus::Truncated);
      EXPECT_EQ(reader.offset(), offsets[k]);
    }
  }
}

TEST_F(CaptureTest, TruncatedHeaderIsReported) {
  const auto p = file("full.refcap");
  write_sample(p);
  const std::string bytes = refmap::testing::read_file(p);
  for (std::size_t cut = 0; cut < kCaptureHeaderSize; ++cut) {
    SCOPED_TRACE("cut at " + std::to_string(cut));
    const auto t = file("cut.refcap");
    write_bytes(t, bytes.substr(0, cut));
    CaptureReader reader(t);
    EXPECT_FALSE(reader.next());
    EXPECT_EQ(reader.status(),
              cut < kCaptureMagic.size() ? CaptureStatus::BadHeader : CaptureStatus::Truncated);
    EXPECT_FALSE(reader.message().empty());
  }
}

TEST_F(CaptureTest, FlippedByteIsCorruptAtThatRecord) {
  const auto p = file("full.refcap");
  const auto offsets = write_sample(p);
  const std::string bytes = refmap::testing::read_file(p);
  const std::size_t k = 3;  // a record in the middle
  for (std::size_t pos = offsets[k]; pos < offsets[k + 1]; ++pos) {
    SCOPED_TRACE("flip at " + std::to_string(pos));
    std::string damaged = bytes;
    damaged[pos] = static_cast<char>(damaged[pos] ^ 0x10);
    const auto t = file("flip.refcap");
    write_bytes(t, damaged);
    CaptureReader reader(t);
    expect_prefix(read_all(reader), k);
    EXPECT_EQ(reader.offset(), offsets[k]);
    const bool in_length = pos >= offsets[k] + 9 && pos < offsets[k] + kRecordHeaderSize;
    if (in_length) {
      // A longer length may run past the end of the file: indistinguishable from a cut.
      EXPECT_TRUE(reader.status() == CaptureStatus::Corrupt ||
                  reader.status() == CaptureStatus::Truncated);
    } else {
      EXPECT_EQ(reader.status(), CaptureStatus::Corrupt);
      EXPECT_NE(reader.message().find("record 3 at byte offset " + std::to_string(offsets[k])),
                std::string::npos)
          << reader.message();
    }
  }
}

TEST_F(CaptureTest, ImpossibleLengthIsCorruptNotAnAllocation) {
  const auto p = file("full.refcap");
  const auto offsets = write_sample(p);
  std::string bytes = refmap::testing::read_file(p);
  bytes[offsets[2] + 12] = static_cast<char>(0x7f);  // length ~2 GiB
  const auto t = file("len.refcap");
  write_bytes(t, bytes);
  CaptureReader reader(t);
  expect_prefix(read_all(reader), 2);
  EXPECT_EQ(reader.status(), CaptureStatus::Corrupt);
  EXPECT_EQ(reader.offset(), offsets[2]);
}

TEST_F(CaptureTest, BadMagicVersionAndHeaderAreClearErrors) {
  const auto p = file("full.refcap");
  write_sample(p);
  const std::string bytes = refmap::testing::read_file(p);

  std::string magic = bytes;
  magic[0] = 'X';
  write_bytes(file("magic.refcap"), magic);
  CaptureReader bad_magic(file("magic.refcap"));
  EXPECT_FALSE(bad_magic.next());
  EXPECT_EQ(bad_magic.status(), CaptureStatus::BadHeader);
  EXPECT_NE(bad_magic.message().find("magic"), std::string::npos) << bad_magic.message();

  std::string version = bytes;
  version[10] = 2;
  write_bytes(file("version.refcap"), version);
  CaptureReader bad_version(file("version.refcap"));
  EXPECT_FALSE(bad_version.next());
  EXPECT_EQ(bad_version.status(), CaptureStatus::UnsupportedVersion);
  EXPECT_NE(bad_version.message().find("version 2"), std::string::npos) << bad_version.message();

  std::string header = bytes;
  header[20] = static_cast<char>(header[20] ^ 1);  // inside the creation time
  write_bytes(file("header.refcap"), header);
  CaptureReader bad_header(file("header.refcap"));
  EXPECT_FALSE(bad_header.next());
  EXPECT_EQ(bad_header.status(), CaptureStatus::BadHeader);
  EXPECT_NE(bad_header.message().find("CRC"), std::string::npos) << bad_header.message();

  CaptureReader missing(file("does-not-exist.refcap"));
  EXPECT_FALSE(missing.next());
  EXPECT_EQ(missing.status(), CaptureStatus::IoError);
  EXPECT_NE(missing.message().find("does-not-exist"), std::string::npos);
}

TEST_F(CaptureTest, PlainByteFilesReadAsOneSensorRecordWhenAccepted) {
  const std::string raw = "VV\n00P\nVEND:x;?\n\n";
  write_bytes(file("plain.raw"), raw);
  CaptureReader strict(file("plain.raw"));
  EXPECT_EQ(strict.status(), CaptureStatus::BadHeader);

  CaptureReader reader(file("plain.raw"), /*accept_plain_bytes=*/true);
  EXPECT_TRUE(reader.plain_bytes());
  auto r = reader.next();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->type, RecordType::SensorBytes);
  EXPECT_EQ(r->payload, raw);
  EXPECT_EQ(r->host_time_ns, 0);
  EXPECT_FALSE(reader.next());
  EXPECT_EQ(reader.status(), CaptureStatus::Complete);

  write_bytes(file("empty.raw"), "");
  CaptureReader empty(file("empty.raw"), true);
  EXPECT_TRUE(empty.plain_bytes());
  EXPECT_FALSE(empty.next());
  EXPECT_EQ(empty.status(), CaptureStatus::Complete);
}

TEST_F(CaptureTest, RecordsOfUnknownTypeAreSkippedWhenIntact) {
  const auto p = file("unknown.refcap");
  {
    CaptureWriter writer(p);
    writer.write_record(RecordType::SensorBytes, 1, "first");
  }
  // A record of type 200 appended by hand, CRC over type + time + length + payload.
  std::string rec(kRecordHeaderSize, '\0');
  rec[0] = static_cast<char>(200);
  rec[9] = 3;
  rec += "abc";
  boost::crc_32_type crc;
  crc.process_bytes(rec.data(), rec.size());
  const std::uint32_t c = crc.checksum();
  for (int i = 0; i < 4; ++i) rec += static_cast<char>((c >> (8 * i)) & 0xff);
  std::ofstream(p, std::ios::binary | std::ios::app) << rec;
  {
    std::string tail = refmap::testing::read_file(p);
    CaptureWriter again(file("second.refcap"));
    again.write_record(RecordType::SensorBytes, 2, "second");
    again.close();
    const std::string second = refmap::testing::read_file(file("second.refcap"));
    write_bytes(p, tail + second.substr(kCaptureHeaderSize));
  }
  CaptureReader reader(p);
  auto r = reader.next();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->payload, "first");
  r = reader.next();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->payload, "second");
  EXPECT_EQ(r->index, 2u);
  EXPECT_FALSE(reader.next());
  EXPECT_EQ(reader.status(), CaptureStatus::Complete);
  EXPECT_EQ(reader.unknown_records(), 1u);
}

TEST_F(CaptureTest, WriterRefusesAPathItCannotCreate) {
  EXPECT_THROW(CaptureWriter(file("no-such-dir") / "x.refcap"), std::runtime_error);
}

}  // namespace
}  // namespace refmap::scip
