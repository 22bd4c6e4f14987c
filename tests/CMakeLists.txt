find_package(GTest REQUIRED)
include(GoogleTest)

# Tests read ../shared (real captures, datasets) when it is there and skip with a message
# when it is not; they find bundled files through the source tree.
get_filename_component(REFMAP_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)

# Per-test timeouts (s), scaled for sanitizer builds; the subfolders' suites use them too.
math(EXPR REFMAP_TEST_TIMEOUT "120 * ${REFMAP_TEST_TIMEOUT_SCALE}")
math(EXPR REFMAP_DISCOVERY_TIMEOUT "60 * ${REFMAP_TEST_TIMEOUT_SCALE}")
math(EXPR REFMAP_SCRIPT_TEST_TIMEOUT "300 * ${REFMAP_TEST_TIMEOUT_SCALE}")
# ...and the tests' own waits (tests/support/timeout_scale.hpp, tests/node/refmapd_run.js).
set(REFMAP_TEST_ENVIRONMENT "REFMAP_TEST_TIMEOUT_SCALE=${REFMAP_TEST_TIMEOUT_SCALE}")

# refmap_test_suite(name DIR LIBS ...): one executable per tested folder, from its *_test.cpp.
function(refmap_test_suite name)
  cmake_parse_arguments(ARG "" "DIR" "LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${ARG_DIR}/*_test.cpp)
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE REFMAP_SHARED_DIR="${REFMAP_SHARED_DIR}"
                             REFMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             REFMAP_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  refmap_test_target(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT ${REFMAP_DISCOVERY_TIMEOUT}
                       PROPERTIES TIMEOUT ${REFMAP_TEST_TIMEOUT} ENVIRONMENT ${REFMAP_TEST_ENVIRONMENT})
endfunction()

refmap_test_suite(refmap_scip_tests DIR drivers/scip LIBS refmap_drivers nlohmann_json::nlohmann_json)
add_dependencies(refmap_scip_tests refmap-scip-dump refmap-capture)
refmap_test_suite(refmap_ubh_tests DIR drivers/ubh LIBS refmap_ubh nlohmann_json::nlohmann_json)
add_dependencies(refmap_ubh_tests refmap-scip-dump refmap-capture refmapd)
refmap_test_suite(refmap_motor_tests DIR drivers/motor LIBS refmap_motor refmap_motor_emulator)
add_dependencies(refmap_motor_tests refmap-sim)
refmap_test_suite(refmap_pipeline_tests DIR pipeline LIBS refmap_pipeline refmap_sim)
refmap_test_suite(refmap_sweep_tests DIR pipeline/sweep LIBS refmap_sweep refmap_slam)
refmap_test_suite(refmap_prefilter3d_tests DIR pipeline/prefilter3d LIBS refmap_prefilter3d)
refmap_test_suite(refmap_pipeline3d_tests DIR pipeline/pipeline3d LIBS refmap_pipeline3d refmap_sim3d refmap_motor refmap_motor_emulator)
refmap_test_suite(refmap_postfilter3d_tests DIR pipeline/postfilter3d LIBS refmap_postfilter3d refmap_sim3d refmap_eval3d_lib refmap_map3d)
refmap_test_suite(refmap_slam_tests DIR slam LIBS refmap_slam yaml-cpp)
refmap_test_suite(refmap_map3d_tests DIR slam/map3d LIBS refmap_map3d ${OCTOMAP_LIBRARIES})
target_include_directories(refmap_map3d_tests SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
refmap_test_suite(refmap_eval_tests DIR tools/eval LIBS refmap_eval_lib)
refmap_test_suite(refmap_sim3d_tests DIR tools/sim3d LIBS refmap_sim3d)
refmap_test_suite(refmap_daemon_tests DIR daemon LIBS refmap_daemon yaml-cpp spdlog::spdlog)
add_dependencies(refmap_daemon_tests refmapd refmap-sim refmap-eval refmap-capture)  # tests exec them
add_subdirectory(tools/sim)
add_subdirectory(node)  # issue 17: against the npm reference clients
add_subdirectory(version)  # issue 17: --version of every binary
# Issue 5's libraries each bring their own suite (their CMakeLists.txt call refmap_test_suite).
# No existence check: a suite whose folder went missing is a configuration error, not a suite
# silently dropped from the run.
foreach(dir daemon/http daemon/systemd daemon/persistence tools/pull pipeline/postfilter daemon/cloud daemon/3d
            daemon/progress daemon/image)
  add_subdirectory(${dir})
endforeach()
