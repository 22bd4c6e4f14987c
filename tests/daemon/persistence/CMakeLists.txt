# refmap_persistence_tests, and the helper its kill -9 test starts and kills (test-only: not
# installed).
refmap_test_suite(refmap_persistence_tests DIR . LIBS refmap_persistence refmap_sim)

add_executable(refmap-checkpoint-torture checkpoint_torture_main.cpp)
target_link_libraries(refmap-checkpoint-torture PRIVATE refmap_persistence GTest::gtest)
target_include_directories(refmap-checkpoint-torture PRIVATE ${PROJECT_SOURCE_DIR})
refmap_test_target(refmap-checkpoint-torture)
add_dependencies(refmap_persistence_tests refmap-checkpoint-torture)
