#include "daemon/http/mcap_recorder.hpp"

#include <cstring>

namespace refmap::daemon::http::foxglove {

McapRecorder::McapRecorder(const std::filesystem::path& path, bool with_3d,
                           std::string_view library)
    : path_(path), file_(path, std::ios::binary | std::ios::trunc) {
  if (!file_) {
    error_ = "cannot write " + path.string() + ": " + std::strerror(errno);
    return;
  }
  writer_ = std::make_unique<mcap::McapWriter>(file_, /*profile=*/"", library);
  std::map<std::string_view, std::uint16_t> schemas;  // one record per schema name
  for (Channel c : kAllChannels) {
    const ChannelInfo& info = channel_info(c);
    if (info.needs_3d && !with_3d) continue;
    auto [it, added] = schemas.try_emplace(info.schema_name, 0);
    if (added) it->second = writer_->add_schema(info.schema_name, "jsonschema", info.schema);
    channels_[c] = writer_->add_channel(it->second, info.topic, "json");
  }
}

void McapRecorder::write(Channel channel, std::int64_t time_ns, const std::string& payload) {
  if (!writer_ || !error_.empty()) return;
  const auto it = channels_.find(channel);
  if (it == channels_.end()) return;
  const auto t = static_cast<std::uint64_t>(std::max<std::int64_t>(time_ns, 0));
  writer_->write(it->second, t, t, payload);
  if (!writer_->good()) error_ = "writing " + path_.string() + " failed: " + std::strerror(errno);
}

std::string McapRecorder::close() {
  if (!writer_) return error_;
  if (error_.empty()) {
    writer_->finish();
    file_.close();
    if (!file_) error_ = "writing " + path_.string() + " failed";
  }
  writer_.reset();
  return error_;
}

}  // namespace refmap::daemon::http::foxglove
