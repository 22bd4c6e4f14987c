#include "daemon/mcap/mcap_writer.hpp"

#include <zlib.h>

#include <algorithm>
#include <limits>

namespace refmap::daemon::mcap {

namespace {

constexpr std::string_view kMagic{"\x89MCAP0\r\n", 8};

enum Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// Little-endian primitives and the spec's length-prefixed strings, bytes and maps.
template <typename T>
void put(std::string& out, T value) {
  for (std::size_t i = 0; i < sizeof(T); ++i)
    out.push_back(static_cast<char>((static_cast<std::uint64_t>(value) >> (8 * i)) & 0xff));
}
void put_string(std::string& out, std::string_view s) {
  put<std::uint32_t>(out, static_cast<std::uint32_t>(s.size()));
  out.append(s);
}
std::string record(Opcode op, std::string_view content) {
  std::string r;
  r.reserve(9 + content.size());
  r.push_back(static_cast<char>(op));
  put<std::uint64_t>(r, content.size());
  r.append(content);
  return r;
}
std::uint32_t crc32_of(std::uint32_t crc, std::string_view bytes) {
  // zlib's crc32 is the CRC-32 (ISO-HDLC) the MCAP spec uses; its length is uInt.
  while (!bytes.empty()) {
    const std::size_t n = std::min<std::size_t>(bytes.size(), std::numeric_limits<uInt>::max());
    crc = static_cast<std::uint32_t>(
        ::crc32(crc, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(n)));
    bytes.remove_prefix(n);
  }
  return crc;
}
template <typename K, typename V>
void put_map(std::string& out, const std::map<K, V>& m) {
  std::string entries;
  for (const auto& [k, v] : m) {
    if constexpr (std::is_same_v<K, std::string>) {
      put_string(entries, k);
      put_string(entries, v);
    } else {
      put<K>(entries, k);
      put<V>(entries, v);
    }
  }
  put<std::uint32_t>(out, static_cast<std::uint32_t>(entries.size()));
  out.append(entries);
}

}  // namespace

McapWriter::McapWriter(std::ostream& out, std::string_view profile, std::string_view library,
                       std::size_t chunk_bytes)
    : out_(out), chunk_bytes_(chunk_bytes) {
  emit(kMagic);
  std::string header;
  put_string(header, profile);
  put_string(header, library);
  emit(record(kHeader, header));
}

void McapWriter::emit(std::string_view bytes) {
  out_.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  offset_ += bytes.size();
  data_crc_ = crc32_of(data_crc_, bytes);
}

std::uint16_t McapWriter::add_schema(std::string_view name, std::string_view encoding,
                                     std::string_view data) {
  const std::uint16_t id = next_schema_++;
  std::string c;
  put<std::uint16_t>(c, id);
  put_string(c, name);
  put_string(c, encoding);
  put_string(c, data);  // bytes: u32 length + data, as a string
  const std::string r = record(kSchema, c);
  emit(r);
  schemas_ += r;
  return id;
}

std::uint16_t McapWriter::add_channel(std::uint16_t schema_id, std::string_view topic,
                                      std::string_view message_encoding,
                                      const std::map<std::string, std::string>& metadata) {
  const std::uint16_t id = next_channel_++;
  std::string c;
  put<std::uint16_t>(c, id);
  put<std::uint16_t>(c, schema_id);
  put_string(c, topic);
  put_string(c, message_encoding);
  put_map(c, metadata);
  const std::string r = record(kChannel, c);
  emit(r);
  channels_ += r;
  return id;
}

void McapWriter::write(std::uint16_t channel_id, std::uint64_t log_time, std::uint64_t publish_time,
                       std::string_view data) {
  if (finished_) return;
  std::string c;
  c.reserve(22 + data.size());
  put<std::uint16_t>(c, channel_id);
  put<std::uint32_t>(c, sequence_[channel_id]++);
  put<std::uint64_t>(c, log_time);
  put<std::uint64_t>(c, publish_time);
  c.append(data);
  if (chunk_.empty()) {
    chunk_start_ = chunk_end_ = log_time;
  }
  chunk_start_ = std::min(chunk_start_, log_time);
  chunk_end_ = std::max(chunk_end_, log_time);
  chunk_index_[channel_id].emplace_back(log_time, chunk_.size());
  chunk_ += record(kMessage, c);
  first_time_ = message_count_ == 0 ? log_time : std::min(first_time_, log_time);
  last_time_ = std::max(last_time_, log_time);
  ++message_count_;
  ++channel_counts_[channel_id];
  if (chunk_.size() >= chunk_bytes_) flush_chunk();
}

void McapWriter::flush_chunk() {
  if (chunk_.empty()) return;
  ChunkIndex index{chunk_start_, chunk_end_, offset_, 0, {}, 0, chunk_.size()};
  std::string c;
  put<std::uint64_t>(c, chunk_start_);
  put<std::uint64_t>(c, chunk_end_);
  put<std::uint64_t>(c, chunk_.size());        // uncompressed size
  put<std::uint32_t>(c, crc32_of(0, chunk_));  // uncompressed CRC
  put_string(c, "");                           // no compression
  put<std::uint64_t>(c, chunk_.size());
  c += chunk_;
  const std::string chunk = record(kChunk, c);
  emit(chunk);
  index.chunk_length = chunk.size();
  const std::uint64_t indexes_start = offset_;
  for (const auto& [channel, entries] : chunk_index_) {
    std::string m;
    put<std::uint16_t>(m, channel);
    put<std::uint32_t>(m, static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [time, at] : entries) {
      put<std::uint64_t>(m, time);
      put<std::uint64_t>(m, at);
    }
    index.index_offsets[channel] = offset_;
    emit(record(kMessageIndex, m));
  }
  index.index_length = offset_ - indexes_start;
  chunk_indexes_.push_back(std::move(index));
  chunk_.clear();
  chunk_index_.clear();
}

void McapWriter::finish() {
  if (finished_) return;
  flush_chunk();
  finished_ = true;
  std::string data_end;
  put<std::uint32_t>(data_end, data_crc_);
  emit(record(kDataEnd, data_end));

  // Summary: schemas, channels, statistics, chunk indexes; then one offset per group.
  const std::uint64_t summary_start = offset_;
  std::uint32_t summary_crc = 0;
  struct Group {
    Opcode op;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto summary = [&](Opcode op, std::string_view bytes) {
    if (bytes.empty()) return;
    groups.push_back({op, offset_, bytes.size()});
    emit(bytes);
    summary_crc = crc32_of(summary_crc, bytes);
  };
  summary(kSchema, schemas_);
  summary(kChannel, channels_);
  std::string stats;
  put<std::uint64_t>(stats, message_count_);
  put<std::uint16_t>(stats, static_cast<std::uint16_t>(next_schema_ - 1));
  put<std::uint32_t>(stats, static_cast<std::uint32_t>(next_channel_ - 1));
  put<std::uint32_t>(stats, 0);  // attachments
  put<std::uint32_t>(stats, 0);  // metadata
  put<std::uint32_t>(stats, static_cast<std::uint32_t>(chunk_indexes_.size()));
  put<std::uint64_t>(stats, first_time_);
  put<std::uint64_t>(stats, last_time_);
  put_map(stats, channel_counts_);
  summary(kStatistics, record(kStatistics, stats));
  std::string indexes;
  for (const ChunkIndex& i : chunk_indexes_) {
    std::string c;
    put<std::uint64_t>(c, i.start_time);
    put<std::uint64_t>(c, i.end_time);
    put<std::uint64_t>(c, i.chunk_offset);
    put<std::uint64_t>(c, i.chunk_length);
    put_map(c, i.index_offsets);
    put<std::uint64_t>(c, i.index_length);
    put_string(c, "");
    put<std::uint64_t>(c, i.chunk_size);  // compressed = uncompressed
    put<std::uint64_t>(c, i.chunk_size);
    indexes += record(kChunkIndex, c);
  }
  summary(kChunkIndex, indexes);
  const std::uint64_t summary_offset_start = offset_;
  for (const Group& g : groups) {
    std::string c;
    put<std::uint8_t>(c, g.op);
    put<std::uint64_t>(c, g.start);
    put<std::uint64_t>(c, g.length);
    const std::string r = record(kSummaryOffset, c);
    emit(r);
    summary_crc = crc32_of(summary_crc, r);
  }
  // The footer's CRC covers the summary up to and including the footer's own first fields.
  std::string footer_head;
  footer_head.push_back(static_cast<char>(kFooter));
  put<std::uint64_t>(footer_head, 8 + 8 + 4);
  put<std::uint64_t>(footer_head, summary_start);
  put<std::uint64_t>(footer_head, summary_offset_start);
  summary_crc = crc32_of(summary_crc, footer_head);
  std::string footer = footer_head;
  put<std::uint32_t>(footer, summary_crc);
  emit(footer);
  emit(kMagic);
  out_.flush();
}

}  // namespace refmap::daemon::mcap
