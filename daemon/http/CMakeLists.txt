# refmap_http: the live map server (Boost.Beast HTTP/1.1 + WebSocket), docs/api.md (issue 5).
include(${PROJECT_SOURCE_DIR}/cmake/EmbedText.cmake)

# Foxglove's JSON Schemas (generated from @foxglove/schemas by scripts/generate-foxglove-schemas.sh)
# go into the binary: no file, no network at run time.
file(GLOB foxglove_schemas CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/foxglove_schemas/*.json)
refmap_embed_texts(${CMAKE_CURRENT_BINARY_DIR}/foxglove_schema_texts.cpp
                   NAMESPACE refmap::daemon::http::foxglove FUNCTION embedded_schema FILES ${foxglove_schemas})
# The live page of GET / (docs/page.md), likewise.
file(GLOB page_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/page/*)
refmap_embed_texts(${CMAKE_CURRENT_BINARY_DIR}/live_page_files.cpp
                   NAMESPACE refmap::daemon::http FUNCTION embedded_page_file FILES ${page_files})

add_library(refmap_http STATIC
  http_options.cpp
  http_counters.cpp
  map_encoding.cpp
  map_overlay.cpp
  api_json.cpp
  rate_limiter.cpp
  live_queue.cpp
  api_router.cpp
  api_router_3d.cpp
  http_responses.cpp
  cross_origin.cpp
  api_server.cpp
  http_session.cpp
  live_session.cpp
  map_tiles.cpp
  foxglove_channels.cpp
  foxglove_messages.cpp
  foxglove_hub.cpp
  foxglove_publisher.cpp
  mcap_recorder.cpp
  live_page.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/live_page_files.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/foxglove_schema_texts.cpp)
target_include_directories(refmap_http PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_http PUBLIC refmap_pipeline Boost::headers nlohmann_json::nlohmann_json
                      refmap_image Threads::Threads refmap_mcap PRIVATE refmap_pcd refmap_version spdlog::spdlog)
refmap_strict(refmap_http)
