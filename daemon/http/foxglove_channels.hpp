// The channels refmapd publishes to Foxglove clients and MCAP recordings (docs/foxglove.md):
// topic, Foxglove schema name and the schema's JSON text (embedded at build time from
// daemon/http/foxglove_schemas/, generated from the npm package @foxglove/schemas by
// scripts/generate-foxglove-schemas.sh). Pure.
#pragma once

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string_view>

namespace refmap::daemon::http::foxglove {

// Channel ids are fixed: a client that reconnects finds the same ids.
enum class Channel : std::uint32_t {
  kMap = 1,         // /map               foxglove.Grid
  kScanEcho0 = 2,   // /scan/echo0        foxglove.LaserScan (the sensor's first echo)
  kScanEcho1 = 3,   // /scan/echo1
  kScanEcho2 = 4,   // /scan/echo2
  kTransforms = 5,  // /tf                foxglove.FrameTransform (map->base_link, base_link->laser)
  kTrajectory = 6,  // /trajectory        foxglove.PosesInFrame
  kObjects = 7,     // /objects           foxglove.SceneUpdate
  kMap3d = 8,       // /map3d/occupied    foxglove.PointCloud (with the rig)
  kSweep = 9,       // /map3d/sweep       foxglove.PointCloud (with the rig)
};
inline constexpr std::array<Channel, 9> kAllChannels = {
    Channel::kMap,       Channel::kScanEcho0,  Channel::kScanEcho1,
    Channel::kScanEcho2, Channel::kTransforms, Channel::kTrajectory,
    Channel::kObjects,   Channel::kMap3d,      Channel::kSweep};
inline constexpr int kScanEchoChannels = 3;  // the UTM-30LX-EW reports up to three echoes

struct ChannelInfo {
  Channel id;
  std::string_view topic;
  std::string_view schema_name;  // e.g. "foxglove.Grid"
  std::string_view schema;       // its JSON Schema text
  bool needs_3d;                 // advertised only when the 3D stage runs
};

const ChannelInfo& channel_info(Channel channel);
inline std::uint32_t id_of(Channel c) { return static_cast<std::uint32_t>(c); }
inline Channel scan_channel(int echo) {
  return static_cast<Channel>(id_of(Channel::kScanEcho0) + static_cast<std::uint32_t>(echo));
}

// The embedded schema text of a file in daemon/http/foxglove_schemas/ ("Grid.json"), empty
// when there is none (generated source, cmake/EmbedText.cmake).
std::string_view embedded_schema(std::string_view file_name);

// The ws-protocol "advertise" entry of a channel: {"id", "topic", "encoding": "json",
// "schemaName", "schema", "schemaEncoding": "jsonschema"}.
nlohmann::json advertised(const ChannelInfo& channel);

}  // namespace refmap::daemon::http::foxglove
