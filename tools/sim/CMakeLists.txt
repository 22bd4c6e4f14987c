# refmap-sim simulation core: scene format, trajectory, ray tracer, ground truth (issue 3).
# scene_yaml, beam_tracer (echo.hpp) and truth_json also serve the 3D world (world3d/).
add_library(refmap_sim STATIC
  scene_yaml.cpp
  scene.cpp
  trajectory.cpp
  segment_grid.cpp
  beam_tracer.cpp
  raytracer.cpp
  truth_json.cpp
  seen_parts.cpp
  truth.cpp)
target_include_directories(refmap_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_sim PUBLIC yaml-cpp nlohmann_json::nlohmann_json)
refmap_strict(refmap_sim)

# server + executable: see below

# The simulated sensor's SCIP server (protocol state machine + TCP front end) and refmap-sim.
add_library(refmap_sim_server STATIC
  sensor_state.cpp
  server.cpp)
target_include_directories(refmap_sim_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_sim_server PUBLIC refmap_scip_codec Boost::headers Threads::Threads)
refmap_strict(refmap_sim_server)

refmap_executable(refmap-sim SOURCES main.cpp
                  LIBS refmap_sim refmap_sim_server Boost::program_options)

# The emulated Dynamixel XM430 of the rotating rig (issue 7): the pure servo state machine and
# its pseudo-terminal server (docs/motor.md, "Emulator").
add_library(refmap_motor_emulator STATIC
  motor/xm430_emulator.cpp
  motor/pty_motor_server.cpp)
target_include_directories(refmap_motor_emulator PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_motor_emulator PUBLIC refmap_motor_codec Threads::Threads)
refmap_strict(refmap_motor_emulator)
target_link_libraries(refmap-sim PRIVATE refmap_motor_emulator)

# Issue 7: the 3D world (scenes, tracer, truth) for the spun scanner; refmap-sim serves 3D
# scenes too (docs/simulator-3d.md).
add_subdirectory(world3d)
target_link_libraries(refmap-sim PRIVATE refmap_sim3d)
