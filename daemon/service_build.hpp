// Start-up of a Service (daemon/service.hpp): its parts built from the configuration, in the
// order they depend on each other. Internal to refmap_daemon.
#pragma once

#include "daemon/config.hpp"
#include "daemon/http/http_options.hpp"
#include "daemon/service.hpp"
#include "daemon/service_parts.hpp"

namespace refmap::daemon {

// The 2D pipeline's options: the configuration's, with the overload policy of the mode (live:
// drop the oldest scan; replay: wait) unless pipeline.overload says otherwise.
pipeline::Pipeline2dOptions pipeline_options(const Config& config);

// What observes the 2D pipeline built after them: the live feed, the track log and the 2D
// Post-Filter stage (with postfilter.enabled and the filters on), with postfilter.map_update
// its live map updates.
void add_observers(ServiceParts& p, const Config& config,
                   const pipeline::Pipeline2dOptions& options);

// The pipelines (the 2D one resumed from a checkpoint with checkpoint.resume), the rig's motor
// and 3D stage (rig.enabled), the session recorder (record) and the source of the mode; starts
// the motor. Throws (SimError, std::exception) naming what is wrong: no scene or capture, an
// unreadable checkpoint, a key that needs state_dir.
void build_parts(ServiceParts& p, const Config& config, const RunOptions& run,
                 const pipeline::Pipeline2dOptions& options);

http::HttpOptions to_http_options(const HttpConfig& c);

}  // namespace refmap::daemon
