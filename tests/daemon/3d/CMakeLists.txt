# refmapd in 3D (issue 7), end to end: real refmapd and refmap-sim processes over loopback TCP and
# a real pseudo-terminal (the emulated servo); map3d.bt read back with OctoMap itself.
refmap_test_suite(refmap_daemon3d_tests DIR . LIBS nlohmann_json::nlohmann_json Boost::headers Threads::Threads
                  ${OCTOMAP_LIBRARIES})
target_include_directories(refmap_daemon3d_tests SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
add_dependencies(refmap_daemon3d_tests refmapd refmap-sim)
