# Tests of refmap-sim (tools/sim): the simulation core, the SCIP server, and the refmap-sim
# process serving 2D and 3D scenes (with the emulated rig motor driven by the real driver).
find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB REFMAP_SIM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(refmap_sim_tests ${REFMAP_SIM_TEST_SOURCES})
target_link_libraries(refmap_sim_tests PRIVATE refmap_sim refmap_sim_server refmap_sim3d
                      refmap_drivers refmap_motor GTest::gtest_main)
target_compile_definitions(refmap_sim_tests PRIVATE REFMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           REFMAP_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(refmap_sim_tests refmap-sim)
refmap_test_target(refmap_sim_tests)
gtest_discover_tests(refmap_sim_tests DISCOVERY_TIMEOUT ${REFMAP_DISCOVERY_TIMEOUT}
                     PROPERTIES TIMEOUT ${REFMAP_TEST_TIMEOUT} ENVIRONMENT ${REFMAP_TEST_ENVIRONMENT})
