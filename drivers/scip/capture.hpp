// Capture files: what came off the wire, with host times (format: docs/capture-format.md).
//
// Binary, little-endian: a fixed header (magic "REFMAPCAP\0", version, creation times, CRC),
// then records {u8 type, i64 host_time_ns, u32 length, payload, u32 CRC-32}. Every record
// carries its own CRC so that a truncated or damaged file is read up to its last good record
// and the damage is reported (status + offset), never trusted.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include "drivers/scip/client.hpp"

namespace refmap::scip {

inline constexpr std::string_view kCaptureMagic{"REFMAPCAP\0", 10};
inline constexpr std::uint16_t kCaptureVersion = 1;
inline constexpr std::size_t kCaptureHeaderSize = 34;  // magic .. header CRC
inline constexpr std::size_t kRecordHeaderSize = 13;   // type, time, length
inline constexpr std::size_t kRecordOverhead = kRecordHeaderSize + 4;
// Larger payloads are split by the writer; a larger length in a file means damage.
inline constexpr std::uint32_t kMaxRecordPayload = 1u << 20;

enum class RecordType : std::uint8_t {
  SensorBytes = 1,   // bytes received from the sensor; time = host receive time
  HostRequest = 2,   // bytes the host sent; time = host send time
  SessionStart = 3,  // a TCP connection was established (empty payload)
  DeviceInfo = 4,    // the handshake's raw VV, PP, II replies (see encode_device_payload)
};
std::string_view to_string(RecordType type);

struct CaptureHeader {
  std::uint16_t version = kCaptureVersion;
  std::int64_t created_unix_ns = 0;  // system clock at creation (wall time)
  std::int64_t created_host_ns = 0;  // steady clock at the same instant: maps record times
};

struct CaptureRecord {
  RecordType type;
  std::int64_t host_time_ns;     // steady clock
  std::string_view payload;      // valid until the next call of CaptureReader::next()
  std::uint64_t index;           // 0-based record number
  std::uint64_t offset;          // file offset of the record's first byte
  std::uint64_t payload_offset;  // file offset of the payload's first byte
};

// The raw reply bytes of a DeviceInfo record: three (u32 length, bytes) fields VV, PP, II.
struct DeviceReplies {
  std::string vv, pp, ii;
};
std::string encode_device_payload(std::string_view vv, std::string_view pp, std::string_view ii);
std::optional<DeviceReplies> decode_device_payload(std::string_view payload);
// Parses the raw replies with ReplyParser into a DeviceInfo (fields left empty if absent).
DeviceInfo device_info_from_replies(const DeviceReplies& replies);

// Writes a capture as a WireTap of the client. The constructor throws std::runtime_error if
// the file cannot be created; afterwards write errors never throw into the caller's I/O
// loop: the writer stops, good() turns false and error() says why. Thread-safe.
class CaptureWriter : public WireTap {
 public:
  explicit CaptureWriter(const std::filesystem::path& path);
  // With the header's creation times instead of the clocks' (a conversion of a recording).
  CaptureWriter(const std::filesystem::path& path, const CaptureHeader& times);
  ~CaptureWriter() override;
  CaptureWriter(const CaptureWriter&) = delete;
  CaptureWriter& operator=(const CaptureWriter&) = delete;

  void on_connected(std::int64_t host_time_ns) override;
  void on_bytes(Direction dir, std::int64_t host_time_ns, std::string_view bytes) override;
  void on_device(const DeviceInfo& device) override;

  // Appends one record (payloads above kMaxRecordPayload become several records).
  void write_record(RecordType type, std::int64_t host_time_ns, std::string_view payload);
  void flush();
  void close();
  std::uint64_t bytes_written() const;
  bool good() const;
  std::string error() const;
  const std::filesystem::path& path() const { return path_; }

 private:
  // Seam for size-based rotation (issue 5): every byte goes through write_locked(), so a
  // rotating writer can close at a record boundary, open the next file, write its header
  // and repeat the last SessionStart and DeviceInfo records there.
  void write_locked(std::string_view bytes);
  void write_header_locked(const CaptureHeader& times);

  std::filesystem::path path_;
  mutable std::mutex mutex_;
  std::FILE* file_ = nullptr;
  std::uint64_t bytes_written_ = 0;
  std::string error_;
  std::int64_t last_time_ns_ = 0;  // DeviceInfo records take the time of the latest record
};

enum class CaptureStatus : std::uint8_t {
  Reading,             // not at the end yet
  Complete,            // the file ended at a record boundary
  Truncated,           // the file ends inside a record (or the header) at offset()
  Corrupt,             // a record at offset() fails its CRC or has an impossible length
  BadHeader,           // not a capture (magic missing) or a damaged header
  UnsupportedVersion,  // a capture of a format version this reader does not know
  IoError,             // the file cannot be opened or read
};
std::string_view to_string(CaptureStatus status);

// Reads a capture record by record into a reused buffer. Never throws on file content.
// With accept_plain_bytes, a file without the magic is a plain byte file of sensor output
// (like ../shared/captures/*.raw): it reads as SensorBytes records of up to
// kMaxRecordPayload bytes (one record for the shared captures) with host_time_ns = 0.
class CaptureReader {
 public:
  explicit CaptureReader(const std::filesystem::path& path, bool accept_plain_bytes = false);
  ~CaptureReader();
  CaptureReader(const CaptureReader&) = delete;
  CaptureReader& operator=(const CaptureReader&) = delete;

  // The next good record, or nullopt at the end (status() and message() tell why).
  std::optional<CaptureRecord> next();

  bool plain_bytes() const { return plain_; }
  const CaptureHeader& header() const { return header_; }
  CaptureStatus status() const { return status_; }
  // Empty while reading and when Complete; otherwise one line naming offset and record.
  const std::string& message() const { return message_; }
  // Offset of the first byte not yet accepted: where the damage starts when not Complete.
  std::uint64_t offset() const { return offset_; }
  std::uint64_t records_read() const { return records_; }
  std::uint64_t unknown_records() const { return unknown_; }

 private:
  void fail(CaptureStatus status, std::string message);
  std::size_t read_up_to(char* out, std::size_t n);
  void read_header();

  std::FILE* file_ = nullptr;
  bool plain_ = false;
  CaptureHeader header_{};
  CaptureStatus status_ = CaptureStatus::Reading;
  std::string message_;
  std::uint64_t offset_ = 0;
  std::uint64_t records_ = 0;
  std::uint64_t unknown_ = 0;
  std::string buffer_;  // the current record's payload (plus CRC), reused
};

}  // namespace refmap::scip
