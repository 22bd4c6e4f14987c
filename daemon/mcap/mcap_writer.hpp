// A small MCAP writer (https://mcap.dev/spec, format version 0; Debian 12 packages no C++ MCAP
// library): header, schema and channel records, messages in uncompressed chunks each followed
// by its message indexes, then the summary section (schemas, channels, statistics, chunk
// indexes), summary offsets and the footer, with the data-section, chunk and summary CRC-32s.
// Writes to a std::ostream the caller owns (I/O stays with the caller; docs/foxglove.md).
#pragma once

#include <cstdint>
#include <map>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace refmap::daemon::mcap {

class McapWriter {
 public:
  // Writes the magic and the header record. `chunk_bytes`: a chunk is closed once its records
  // reach this size (1 MiB: what the MCAP reference writers default to).
  McapWriter(std::ostream& out, std::string_view profile, std::string_view library,
             std::size_t chunk_bytes = 1 << 20);
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // Ids from 1 (0 is "no schema"). Schemas and channels go into the data section at once (before
  // any message that refers to them) and into the summary.
  std::uint16_t add_schema(std::string_view name, std::string_view encoding, std::string_view data);
  std::uint16_t add_channel(std::uint16_t schema_id, std::string_view topic,
                            std::string_view message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  // One message; log_time and publish_time in ns. Channels must exist.
  void write(std::uint16_t channel_id, std::uint64_t log_time, std::uint64_t publish_time,
             std::string_view data);
  // The last chunk, data end, summary, footer, magic. Once; nothing may be written afterwards.
  void finish();

  std::uint64_t messages() const { return message_count_; }
  bool good() const { return out_.good(); }

 private:
  struct ChunkIndex {
    std::uint64_t start_time, end_time, chunk_offset, chunk_length;
    std::map<std::uint16_t, std::uint64_t> index_offsets;
    std::uint64_t index_length, chunk_size;
  };
  void emit(std::string_view bytes);  // to the file, counting the offset and the data CRC
  void flush_chunk();

  std::ostream& out_;
  std::size_t chunk_bytes_;
  std::uint64_t offset_ = 0;
  std::uint32_t data_crc_ = 0;
  std::string schemas_, channels_;  // their records again, for the summary
  std::uint16_t next_schema_ = 1, next_channel_ = 1;
  // The open chunk.
  std::string chunk_;
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>>
      chunk_index_;  // channel -> (time, offset)
  std::vector<ChunkIndex> chunk_indexes_;
  // Statistics.
  std::uint64_t message_count_ = 0, first_time_ = 0, last_time_ = 0;
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
  std::map<std::uint16_t, std::uint32_t> sequence_;
  bool finished_ = false;
};

}  // namespace refmap::daemon::mcap
