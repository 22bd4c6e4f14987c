add_subdirectory(sim)
add_subdirectory(eval)
refmap_executable(refmap-scip-dump SOURCES scip_dump/main.cpp
                  LIBS refmap_drivers refmap_ubh nlohmann_json::nlohmann_json Boost::program_options)
# --to-mcap writes with refmapd's MCAP recorder and Foxglove messages (refmap_http, refmap_mcap).
refmap_executable(refmap-capture SOURCES capture/main.cpp capture/refcap_to_mcap.cpp
                  LIBS refmap_drivers refmap_ubh refmap_daemon refmap_http refmap_pipeline
                       refmap_progress Boost::program_options)
add_subdirectory(pull)
if(REFMAP_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
if(REFMAP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
