# refmap_http: the live map server (Boost.Beast HTTP/1.1 + WebSocket), docs/api.md (issue 5).
find_package(PNG REQUIRED)

add_library(refmap_http STATIC
  http_options.cpp
  http_counters.cpp
  map_encoding.cpp
  api_json.cpp
  rate_limiter.cpp
  live_queue.cpp
  api_router.cpp
  cross_origin.cpp
  api_server.cpp)
target_include_directories(refmap_http PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_http PUBLIC refmap_pipeline Boost::headers nlohmann_json::nlohmann_json
                      PNG::PNG Threads::Threads PRIVATE refmap_pcd spdlog::spdlog)
refmap_strict(refmap_http)
