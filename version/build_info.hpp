// The version and build of this binary (version/CMakeLists.txt fills them in).
#pragma once

#include <string>
#include <string_view>

namespace refmap::build {

struct BuildInfo {
  std::string_view version;     // project(VERSION), e.g. "0.1.0"
  std::string_view commit;      // `git describe --always --dirty`, or "unknown" outside git
  std::string_view build_type;  // CMAKE_BUILD_TYPE, e.g. "RelWithDebInfo"
  std::string_view compiler;    // e.g. "GNU 12.2.0"
};

const BuildInfo& info();

// What `PROGRAM --version` prints: "refmapd 0.1.0 (git b2aad76c1234, RelWithDebInfo, GNU 12.2.0)".
std::string version_line(std::string_view program);

// refmap_build_info{version=...,commit=...,build_type=...,compiler=...} 1, with HELP and TYPE,
// in the Prometheus text format.
std::string prometheus_build_info();

}  // namespace refmap::build
