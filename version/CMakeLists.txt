# refmap_version: the version and build every binary reports (--version, GET /api/v1/status,
# refmap_build_info in /metrics, the Debian package), from one source: project(VERSION) in the
# top-level CMakeLists.txt, plus the build (cmake/RefmapVersion.cmake).

# Only this generated file holds the values, so a new commit recompiles one small TU.
configure_file(build_values.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/build_values.cpp @ONLY)
add_library(refmap_version STATIC build_info.cpp ${CMAKE_CURRENT_BINARY_DIR}/generated/build_values.cpp)
target_include_directories(refmap_version PUBLIC ${PROJECT_SOURCE_DIR})
refmap_strict(refmap_version)
