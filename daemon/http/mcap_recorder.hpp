// An MCAP recording of refmapd's Foxglove channels (refmapd --record-mcap FILE,
// docs/foxglove.md): the same topics, schemas (foxglove_schemas/) and JSON messages a Foxglove
// client gets live, every scan and every pose included, so a run opens in Foxglove afterwards.
// Written on the server thread as the messages come (chunks of 1 MiB); close() writes the
// summary. A file that cannot be written is reported, and the run goes on without it.
#pragma once

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>

#include "daemon/http/foxglove_publisher.hpp"
#include "daemon/mcap/mcap_writer.hpp"

namespace refmap::daemon::http::foxglove {

class McapRecorder final : public MessageSink {
 public:
  // Opens `path` (truncates) and writes the header, schemas and channels (the 3D ones when
  // `with_3d`). Check error() afterwards.
  McapRecorder(const std::filesystem::path& path, bool with_3d, std::string_view library);

  void write(Channel channel, std::int64_t time_ns, const std::string& payload) override;
  // The summary and footer; the file is complete after this. Returns what went wrong, if anything.
  std::string close();

  const std::string& error() const { return error_; }
  std::uint64_t messages() const { return writer_ ? writer_->messages() : 0; }

 private:
  std::filesystem::path path_;
  std::ofstream file_;
  std::unique_ptr<mcap::McapWriter> writer_;
  std::map<Channel, std::uint16_t> channels_;
  std::string error_;
};

}  // namespace refmap::daemon::http::foxglove
