# Tests of the refmap-sim simulation core (tools/sim).
find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB REFMAP_SIM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(refmap_sim_tests ${REFMAP_SIM_TEST_SOURCES})
target_link_libraries(refmap_sim_tests PRIVATE refmap_sim refmap_sim_server refmap_drivers GTest::gtest_main)
target_compile_definitions(refmap_sim_tests PRIVATE REFMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
refmap_strict(refmap_sim_tests)
gtest_discover_tests(refmap_sim_tests)
