#include "daemon/http/foxglove_channels.hpp"

#include <stdexcept>
#include <string>

namespace refmap::daemon::http::foxglove {

namespace {

std::string_view schema_of(std::string_view file) {
  const std::string_view text = embedded_schema(file);
  // The build embeds every file this list names; an empty one is a packaging error.
  if (text.empty())
    throw std::logic_error("foxglove schema " + std::string(file) + " was not embedded");
  return text;
}

std::array<ChannelInfo, kAllChannels.size()> make_channels() {
  const std::string_view grid = schema_of("Grid.json"), scan = schema_of("LaserScan.json"),
                         tf = schema_of("FrameTransform.json"),
                         poses = schema_of("PosesInFrame.json"),
                         scene = schema_of("SceneUpdate.json"),
                         cloud = schema_of("PointCloud.json");
  return {{{Channel::kMap, "/map", "foxglove.Grid", grid, false},
           {Channel::kScanEcho0, "/scan/echo0", "foxglove.LaserScan", scan, false},
           {Channel::kScanEcho1, "/scan/echo1", "foxglove.LaserScan", scan, false},
           {Channel::kScanEcho2, "/scan/echo2", "foxglove.LaserScan", scan, false},
           {Channel::kTransforms, "/tf", "foxglove.FrameTransform", tf, false},
           {Channel::kTrajectory, "/trajectory", "foxglove.PosesInFrame", poses, false},
           {Channel::kObjects, "/objects", "foxglove.SceneUpdate", scene, false},
           {Channel::kMap3d, "/map3d/occupied", "foxglove.PointCloud", cloud, true},
           {Channel::kSweep, "/map3d/sweep", "foxglove.PointCloud", cloud, true}}};
}

}  // namespace

const ChannelInfo& channel_info(Channel channel) {
  static const std::array<ChannelInfo, kAllChannels.size()> channels = make_channels();
  return channels.at(id_of(channel) - 1);
}

nlohmann::json advertised(const ChannelInfo& channel) {
  return {{"id", id_of(channel.id)},  {"topic", channel.topic},
          {"encoding", "json"},       {"schemaName", channel.schema_name},
          {"schema", channel.schema}, {"schemaEncoding", "jsonschema"}};
}

}  // namespace refmap::daemon::http::foxglove
