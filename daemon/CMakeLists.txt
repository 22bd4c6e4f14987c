# The server, the service-manager glue and persistence are libraries of their own, below the
# daemon library that wires them.
add_subdirectory(image)        # PNG encoding and an RGB canvas: refmap_image
add_subdirectory(mcap)         # MCAP writer (issue 17): refmap_mcap
add_subdirectory(http)         # live map server (Boost.Beast): refmap_http
add_subdirectory(systemd)      # sd_notify, watchdog, journal logging: refmap_systemd
add_subdirectory(persistence)  # checkpoints, session recording: refmap_persistence
add_subdirectory(cloud)        # PCD encoding with PCL's io (issue 7): refmap_pcd
add_subdirectory(progress)     # the progress line of replays and evaluations: refmap_progress

# The default scene of mode sim, compiled in (daemon/sim_process.cpp).
set(REFMAP_EMBEDDED_SCENE corridor-glass)
set(scene_file ${PROJECT_SOURCE_DIR}/config/scenes/${REFMAP_EMBEDDED_SCENE}.yaml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${scene_file})
file(READ ${scene_file} REFMAP_EMBEDDED_SCENE_YAML)
configure_file(${PROJECT_SOURCE_DIR}/cmake/embedded_scene.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/daemon/embedded_scene.hpp @ONLY)

# refmap_daemon: configuration, wiring of sources, pipeline and outputs; refmapd is a thin front
# end over it.
# The Service is service.cpp (the run) with its parts (service_parts.cpp) built by
# service_build.cpp, read by service_status.cpp / service_metrics.cpp, controlled by
# service_control.cpp and finished by service_finish.cpp.
add_library(refmap_daemon STATIC config.cpp config_registry.cpp output_files.cpp run_outputs.cpp stop_signal.cpp
                                 sim_process.cpp scan_source.cpp objects_json.cpp stats_json.cpp
                                 progress_report.cpp
                                 service.cpp service_parts.cpp service_build.cpp service_status.cpp
                                 service_metrics.cpp service_control.cpp service_finish.cpp)
target_include_directories(refmap_daemon PUBLIC ${PROJECT_SOURCE_DIR}
                           PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_definitions(refmap_daemon PRIVATE
  REFMAP_SCENES_INSTALL_DIR="${CMAKE_INSTALL_FULL_DATADIR}/refmap/scenes"
  REFMAP_SCENES_SOURCE_DIR="${PROJECT_SOURCE_DIR}/config/scenes")
target_link_libraries(refmap_daemon PUBLIC refmap_pipeline refmap_drivers nlohmann_json::nlohmann_json
                      PUBLIC refmap_postfilter
                      # Issue 7: the 3D stage and the rig's motor (created only with rig.enabled).
                      PUBLIC refmap_motor refmap_pipeline3d
                      PUBLIC refmap_progress  # progress_report.hpp
                      PRIVATE refmap_http refmap_pcd refmap_systemd refmap_persistence yaml-cpp spdlog::spdlog)
refmap_strict(refmap_daemon)

refmap_executable(refmapd SOURCES refmapd_main.cpp
                  LIBS refmap_daemon refmap_systemd Boost::program_options spdlog::spdlog)
add_dependencies(refmapd refmap-sim)  # mode sim runs the refmap-sim beside it
