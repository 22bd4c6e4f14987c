# refmap_persistence: checkpoints of the SLAM state (codec, atomic store, the periodic
# checkpointer) and the session recorder (docs/persistence.md).
add_library(refmap_persistence STATIC
  checkpoint_codec.cpp
  checkpoint_store.cpp
  checkpointer.cpp
  session_recorder.cpp)
target_include_directories(refmap_persistence PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_persistence PUBLIC refmap_pipeline refmap_drivers
                      nlohmann_json::nlohmann_json Boost::headers spdlog::spdlog
                      PRIVATE refmap_version)  # the version written into every checkpoint's metadata
refmap_strict(refmap_persistence)
