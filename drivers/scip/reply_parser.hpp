// Incremental SCIP 2.0 reply parser (protocol spec 2.10, chapter 3).
//
// Fed arbitrary byte chunks; a value, line or reply may be split anywhere. Bytes of one
// reply are gathered up to its terminating empty line, then decoded as a whole, so the
// result does not depend on how the stream was chunked. Every check character is verified.
// Bad input becomes a counted, typed ParseError and the parser resynchronises at the next
// reply. Memory is bounded by Limits; after warm-up a scan reply allocates nothing.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/scip/reply.hpp"

namespace refmap::scip {

enum class ParseErrorKind : std::uint8_t {
  CheckCharacter,  // a line's check character does not match its payload
  Malformed,       // wrong lengths, invalid characters, step count mismatch
  Oversized,       // a line or reply beyond the limits: skipped to the next empty line
  Garbage,         // bytes that are not a reply (skipped up to the next plausible echo)
};
std::string_view to_string(ParseErrorKind kind);

struct ParseError {
  ParseErrorKind kind;
  std::uint64_t offset;  // stream offset of the first byte of the offending reply
  std::string echo;      // the echo line, if one was recognised (may be empty)
  std::string message;
};

struct ParserCounters {
  std::uint64_t bytes = 0;
  std::uint64_t replies = 0;        // delivered replies (any status)
  std::uint64_t scans = 0;          // delivered scans
  std::uint64_t error_status = 0;   // delivered replies whose status is not 00/99
  std::uint64_t check_errors = 0;
  std::uint64_t malformed = 0;
  std::uint64_t oversized = 0;
  std::uint64_t garbage = 0;
  std::uint64_t skipped_blocks = 0;  // blocks of bytes skipped to find the next reply
  // Bursts of skipping: stretches of skipped blocks between delivered replies (a noisy second
  // is one resync however many blocks it took). Before any reply the stream counts as in sync.
  std::uint64_t resyncs = 0;
};

class ReplySink {
 public:
  virtual ~ReplySink() = default;
  virtual void on_reply(const Reply& reply) = 0;
  virtual void on_error(const ParseError& /*error*/) {}
};

class ReplyParser {
 public:
  struct Limits {
    std::size_t max_reply_bytes = 64 * 1024;  // a full 3-echo NE scan is about 23 KiB
    std::size_t max_lines = 1024;
  };

  ReplyParser();
  explicit ReplyParser(Limits limits);

  void feed(std::string_view bytes, ReplySink& sink);
  // Drops a partially received reply (e.g. after a reconnect); counters are kept.
  void reset();
  const ParserCounters& counters() const { return counters_; }
  // Stream offset of the next byte to be fed.
  std::uint64_t offset() const { return stream_offset_; }

 private:
  void end_line(ReplySink& sink);
  void decode_reply(ReplySink& sink);
  void decode_from(std::size_t first_line, ReplySink& sink);
  void decode_measurement(const MeasurementRequest& request, std::size_t first_line,
                          Reply& reply, ReplySink& sink);
  void decode_key_values(std::size_t first_line, Reply& reply, ReplySink& sink);
  void decode_time(std::size_t first_line, Reply& reply, ReplySink& sink);
  void report(ReplySink& sink, ParseErrorKind kind, std::string_view echo, std::string message);
  std::string_view line(std::size_t i) const;
  void start_discarding(ReplySink& sink, std::string message);
  void count_skip();  // a block skipped: counted, and a new burst if the stream was in sync
  void delivered();   // a reply went to the sink: in sync again

  Limits limits_;
  std::string buffer_;                 // bytes of the reply being received, LFs removed
  std::vector<std::uint32_t> line_ends_;  // end offsets of complete lines in buffer_
  std::size_t line_start_ = 0;         // where the current (incomplete) line starts
  std::uint64_t stream_offset_ = 0;
  std::uint64_t reply_offset_ = 0;     // stream offset of the current reply's first byte
  bool discarding_ = false;            // skipping an oversized reply up to an empty line
  bool in_sync_ = true;                // no skip since the last delivered reply
  bool discard_line_empty_ = true;
  std::string data_;                   // joined data-line payloads of a scan
  Scan scan_;
  ParserCounters counters_;
};

}  // namespace refmap::scip
