# The server, the service-manager glue and persistence are libraries of their own, below the
# daemon library that wires them.
add_subdirectory(http)         # live map server (Boost.Beast): refmap_http
add_subdirectory(systemd)      # sd_notify, watchdog, journal logging: refmap_systemd
add_subdirectory(persistence)  # checkpoints, session recording: refmap_persistence

# refmap_daemon: configuration, wiring of sources, pipeline and outputs; refmapd is a thin front
# end over it.
add_library(refmap_daemon STATIC config.cpp config_registry.cpp run_outputs.cpp stop_signal.cpp)
target_include_directories(refmap_daemon PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_daemon PUBLIC refmap_pipeline refmap_drivers nlohmann_json::nlohmann_json
                      PRIVATE yaml-cpp)
refmap_strict(refmap_daemon)

refmap_executable(refmapd SOURCES refmapd_main.cpp
                  LIBS refmap_daemon Boost::program_options spdlog::spdlog)
