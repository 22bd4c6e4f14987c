# refmap_mcap: a small MCAP writer (issue 17; Debian 12 has no C++ MCAP package), docs/foxglove.md.
find_package(ZLIB REQUIRED)
add_library(refmap_mcap STATIC mcap_writer.cpp)
target_include_directories(refmap_mcap PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_mcap PRIVATE ZLIB::ZLIB)
refmap_strict(refmap_mcap)
