# sd_notify against a notify socket the test binds, the watchdog on a real (and a wedged)
# Pipeline2d, logging targets, the unit (systemd-analyze verify) and `cmake --install`.
refmap_test_suite(refmap_systemd_tests DIR . LIBS refmap_systemd refmap_pipeline refmap_sim)
target_compile_definitions(refmap_systemd_tests PRIVATE REFMAP_BUILD_DIR="${PROJECT_BINARY_DIR}"
                           REFMAP_CMAKE_COMMAND="${CMAKE_COMMAND}")
# verify checks that ExecStart's binary exists; the install test installs it when it is built.
if(TARGET refmapd)
  add_dependencies(refmap_systemd_tests refmapd)
endif()
