#include "drivers/scip/capture.hpp"

#include <array>
#include <boost/crc.hpp>
#include <boost/endian/conversion.hpp>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <variant>

#include "drivers/scip/reply_parser.hpp"

namespace refmap::scip {
namespace {

// Explicit little-endian packing (Boost.Endian): the file layout does not depend on the host.
template <typename T>
void put_le(char* out, T value) {
  boost::endian::endian_store<T, sizeof(T), boost::endian::order::little>(reinterpret_cast<unsigned char*>(out), value);
}

template <typename T>
T get_le(const char* in) {
  return boost::endian::endian_load<T, sizeof(T), boost::endian::order::little>(
      reinterpret_cast<const unsigned char*>(in));
}

std::uint32_t crc32(std::string_view a, std::string_view b = {}) {
  boost::crc_32_type crc;
  crc.process_bytes(a.data(), a.size());
  crc.process_bytes(b.data(), b.size());
  return crc.checksum();
}

bool known_type(std::uint8_t t) {
  return t >= static_cast<std::uint8_t>(RecordType::SensorBytes) &&
         t <= static_cast<std::uint8_t>(RecordType::DeviceInfo);
}

std::int64_t now_ns(auto clock_now) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(clock_now.time_since_epoch()).count();
}

std::string at(std::uint64_t record, std::uint64_t offset) {
  return "record " + std::to_string(record) + " at byte offset " + std::to_string(offset);
}

}  // namespace

std::string_view to_string(RecordType type) {
  switch (type) {
    case RecordType::SensorBytes:
      return "sensor_bytes";
    case RecordType::HostRequest:
      return "host_request";
    case RecordType::SessionStart:
      return "session_start";
    case RecordType::DeviceInfo:
      return "device_info";
  }
  return "unknown";
}

std::string_view to_string(CaptureStatus status) {
  switch (status) {
    case CaptureStatus::Reading:
      return "reading";
    case CaptureStatus::Complete:
      return "complete";
    case CaptureStatus::Truncated:
      return "truncated";
    case CaptureStatus::Corrupt:
      return "corrupt";
    case CaptureStatus::BadHeader:
      return "bad_header";
    case CaptureStatus::UnsupportedVersion:
      return "unsupported_version";
    case CaptureStatus::IoError:
      return "io_error";
  }
  return "unknown";
}

// ---- DeviceInfo payload ----------------------------------------------------------------

std::string encode_device_payload(std::string_view vv, std::string_view pp, std::string_view ii) {
  std::string out;
  out.reserve(12 + vv.size() + pp.size() + ii.size());
  for (std::string_view field : {vv, pp, ii}) {
    char len[4];
    put_le<std::uint32_t>(len, static_cast<std::uint32_t>(field.size()));
    out.append(len, 4);
    out.append(field);
  }
  return out;
}

std::optional<DeviceReplies> decode_device_payload(std::string_view payload) {
  DeviceReplies out;
  for (std::string* field : {&out.vv, &out.pp, &out.ii}) {
    if (payload.size() < 4) return std::nullopt;
    const auto len = get_le<std::uint32_t>(payload.data());
    payload.remove_prefix(4);
    if (len > payload.size()) return std::nullopt;
    field->assign(payload.substr(0, len));
    payload.remove_prefix(len);
  }
  if (!payload.empty()) return std::nullopt;
  return out;
}

DeviceInfo device_info_from_replies(const DeviceReplies& replies) {
  struct Sink : ReplySink {
    DeviceInfo* info;
    void on_reply(const Reply& r) override {
      if (auto* v = std::get_if<VersionInfo>(&r.body)) info->version = *v;
      if (auto* p = std::get_if<SensorParams>(&r.body)) info->params = *p;
      if (auto* s = std::get_if<StateInfo>(&r.body)) info->state = *s;
    }
  };
  DeviceInfo info;
  info.vv_reply = replies.vv;
  info.pp_reply = replies.pp;
  info.ii_reply = replies.ii;
  Sink sink;
  sink.info = &info;
  ReplyParser parser;
  // Each reply on its own parser state: a damaged one must not swallow the next.
  for (const std::string* raw : {&replies.vv, &replies.pp, &replies.ii}) {
    parser.feed(*raw, sink);
    parser.reset();
  }
  return info;
}

// ---- Writer -----------------------------------------------------------------------------

CaptureWriter::CaptureWriter(const std::filesystem::path& path)
    : CaptureWriter(path, CaptureHeader{kCaptureVersion,
                                        now_ns(std::chrono::system_clock::now()),
                                        now_ns(std::chrono::steady_clock::now())}) {}

CaptureWriter::CaptureWriter(const std::filesystem::path& path, const CaptureHeader& times)
    : path_(path) {
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) {
    throw std::runtime_error("cannot create capture " + path.string() + ": " +
                             std::strerror(errno));
  }
  std::lock_guard lock(mutex_);
  write_header_locked(times);
}

CaptureWriter::~CaptureWriter() { close(); }

void CaptureWriter::write_header_locked(const CaptureHeader& times) {
  std::array<char, kCaptureHeaderSize> h{};
  std::memcpy(h.data(), kCaptureMagic.data(), kCaptureMagic.size());
  put_le<std::uint16_t>(h.data() + 10, kCaptureVersion);
  put_le<std::uint16_t>(h.data() + 12, 0);  // flags, reserved
  put_le<std::int64_t>(h.data() + 14, times.created_unix_ns);
  put_le<std::int64_t>(h.data() + 22, times.created_host_ns);
  put_le<std::uint32_t>(h.data() + 30, crc32(std::string_view(h.data(), 30)));
  write_locked(std::string_view(h.data(), h.size()));
}

void CaptureWriter::write_locked(std::string_view bytes) {
  if (!file_ || !error_.empty() || bytes.empty()) return;
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
    error_ = "write to " + path_.string() + " failed: " + std::strerror(errno);
    return;
  }
  bytes_written_ += bytes.size();
}

void CaptureWriter::write_record(RecordType type, std::int64_t host_time_ns,
                                 std::string_view payload) {
  std::lock_guard lock(mutex_);
  last_time_ns_ = host_time_ns;
  do {
    const std::string_view part = payload.substr(0, kMaxRecordPayload);
    payload.remove_prefix(part.size());
    std::array<char, kRecordHeaderSize> h{};
    h[0] = static_cast<char>(type);
    put_le<std::int64_t>(h.data() + 1, host_time_ns);
    put_le<std::uint32_t>(h.data() + 9, static_cast<std::uint32_t>(part.size()));
    std::array<char, 4> crc{};
    put_le<std::uint32_t>(crc.data(), crc32(std::string_view(h.data(), h.size()), part));
    write_locked(std::string_view(h.data(), h.size()));
    write_locked(part);
    write_locked(std::string_view(crc.data(), crc.size()));
  } while (!payload.empty());
}

void CaptureWriter::on_connected(std::int64_t host_time_ns) {
  write_record(RecordType::SessionStart, host_time_ns, {});
}

void CaptureWriter::on_bytes(Direction dir, std::int64_t host_time_ns, std::string_view bytes) {
  if (bytes.empty()) return;
  write_record(dir == Direction::FromSensor ? RecordType::SensorBytes : RecordType::HostRequest,
               host_time_ns, bytes);
}

void CaptureWriter::on_device(const DeviceInfo& device) {
  const std::string payload =
      encode_device_payload(device.vv_reply, device.pp_reply, device.ii_reply);
  std::int64_t t;
  {
    std::lock_guard lock(mutex_);
    t = last_time_ns_;
  }
  write_record(RecordType::DeviceInfo, t, payload);
}

void CaptureWriter::flush() {
  std::lock_guard lock(mutex_);
  if (file_ && error_.empty() && std::fflush(file_) != 0)
    error_ = "flush of " + path_.string() + " failed: " + std::strerror(errno);
}

void CaptureWriter::close() {
  std::lock_guard lock(mutex_);
  if (!file_) return;
  if (std::fclose(file_) != 0 && error_.empty())
    error_ = "close of " + path_.string() + " failed: " + std::strerror(errno);
  file_ = nullptr;
}

std::uint64_t CaptureWriter::bytes_written() const {
  std::lock_guard lock(mutex_);
  return bytes_written_;
}

bool CaptureWriter::good() const {
  std::lock_guard lock(mutex_);
  return error_.empty();
}

std::string CaptureWriter::error() const {
  std::lock_guard lock(mutex_);
  return error_;
}

// ---- Reader -----------------------------------------------------------------------------

CaptureReader::CaptureReader(const std::filesystem::path& path, bool accept_plain_bytes) {
  file_ = std::fopen(path.c_str(), "rb");
  if (!file_) {
    fail(CaptureStatus::IoError, "cannot open " + path.string() + ": " + std::strerror(errno));
    return;
  }
  plain_ = accept_plain_bytes;  // decided by read_header()
  read_header();
}

CaptureReader::~CaptureReader() {
  if (file_) std::fclose(file_);
}

void CaptureReader::fail(CaptureStatus status, std::string message) {
  status_ = status;
  message_ = std::move(message);
}

std::size_t CaptureReader::read_up_to(char* out, std::size_t n) {
  std::size_t got = 0;
  while (got < n) {
    const std::size_t r = std::fread(out + got, 1, n - got, file_);
    if (r == 0) break;
    got += r;
  }
  return got;
}

void CaptureReader::read_header() {
  const bool accept_plain = plain_;
  plain_ = false;
  std::array<char, kCaptureHeaderSize> h{};
  const std::size_t n = read_up_to(h.data(), h.size());
  if (std::ferror(file_)) {
    fail(CaptureStatus::IoError, std::string("read error: ") + std::strerror(errno));
    return;
  }
  if (n < kCaptureMagic.size() ||
      std::string_view(h.data(), kCaptureMagic.size()) != kCaptureMagic) {
    if (accept_plain) {
      plain_ = true;
      std::rewind(file_);
      return;
    }
    fail(CaptureStatus::BadHeader, "not a refmap capture: the magic \"REFMAPCAP\\0\" is missing");
    return;
  }
  if (n < 12) {
    fail(CaptureStatus::Truncated,
         "capture truncated at byte offset 0: the file ends inside the header");
    return;
  }
  header_.version = get_le<std::uint16_t>(h.data() + 10);
  if (header_.version != kCaptureVersion) {
    fail(CaptureStatus::UnsupportedVersion, "capture format version " +
                                                std::to_string(header_.version) +
                                                " is not supported (this reader knows version " +
                                                std::to_string(kCaptureVersion) + ")");
    return;
  }
  if (n < kCaptureHeaderSize) {
    fail(CaptureStatus::Truncated,
         "capture truncated at byte offset 0: the file ends inside the header");
    return;
  }
  if (get_le<std::uint32_t>(h.data() + 30) != crc32(std::string_view(h.data(), 30))) {
    fail(CaptureStatus::BadHeader, "capture header damaged: CRC mismatch");
    return;
  }
  header_.created_unix_ns = get_le<std::int64_t>(h.data() + 14);
  header_.created_host_ns = get_le<std::int64_t>(h.data() + 22);
  offset_ = kCaptureHeaderSize;
}

std::optional<CaptureRecord> CaptureReader::next() {
  while (status_ == CaptureStatus::Reading) {
    if (plain_) {
      buffer_.resize(kMaxRecordPayload);
      const std::size_t n = read_up_to(buffer_.data(), buffer_.size());
      if (std::ferror(file_)) {
        fail(CaptureStatus::IoError, "read error at byte offset " + std::to_string(offset_));
        return std::nullopt;
      }
      if (n == 0) {
        status_ = CaptureStatus::Complete;
        return std::nullopt;
      }
      const CaptureRecord r{RecordType::SensorBytes,
                            0,
                            std::string_view(buffer_.data(), n),
                            records_++,
                            offset_,
                            offset_};
      offset_ += n;
      return r;
    }

    std::array<char, kRecordHeaderSize> h{};
    const std::size_t n = read_up_to(h.data(), h.size());
    if (std::ferror(file_)) {
      fail(CaptureStatus::IoError, "read error at " + at(records_, offset_));
      return std::nullopt;
    }
    if (n == 0) {
      status_ = CaptureStatus::Complete;
      return std::nullopt;
    }
    if (n < h.size()) {
      fail(CaptureStatus::Truncated, "capture truncated at byte offset " + std::to_string(offset_) +
                                         ": the file ends inside the header of record " +
                                         std::to_string(records_));
      return std::nullopt;
    }
    const auto type = static_cast<std::uint8_t>(h[0]);
    const auto time = get_le<std::int64_t>(h.data() + 1);
    const auto length = get_le<std::uint32_t>(h.data() + 9);
    if (length > kMaxRecordPayload) {
      fail(CaptureStatus::Corrupt, "capture corrupt: " + at(records_, offset_) + " claims " +
                                       std::to_string(length) + " bytes (limit " +
                                       std::to_string(kMaxRecordPayload) + ")");
      return std::nullopt;
    }
    buffer_.resize(length + 4);
    const std::size_t got = read_up_to(buffer_.data(), buffer_.size());
    if (std::ferror(file_)) {
      fail(CaptureStatus::IoError, "read error at " + at(records_, offset_));
      return std::nullopt;
    }
    if (got < buffer_.size()) {
      fail(CaptureStatus::Truncated, "capture truncated at byte offset " + std::to_string(offset_) +
                                         ": " + at(records_, offset_) + " needs " +
                                         std::to_string(kRecordOverhead + length) +
                                         " bytes, the file has " + std::to_string(n + got));
      return std::nullopt;
    }
    const std::string_view payload(buffer_.data(), length);
    if (get_le<std::uint32_t>(buffer_.data() + length) !=
        crc32(std::string_view(h.data(), h.size()), payload)) {
      fail(CaptureStatus::Corrupt, "capture corrupt: CRC mismatch in " + at(records_, offset_));
      return std::nullopt;
    }
    const CaptureRecord r{static_cast<RecordType>(type), time, payload, records_, offset_,
                          offset_ + kRecordHeaderSize};
    offset_ += kRecordOverhead + length;
    ++records_;
    // A record type from a newer writer of the same version: intact, so skip it.
    if (!known_type(type)) {
      ++unknown_;
      continue;
    }
    return r;
  }
  return std::nullopt;
}

}  // namespace refmap::scip
