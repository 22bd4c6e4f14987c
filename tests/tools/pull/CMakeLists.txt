find_package(PNG REQUIRED)
refmap_test_suite(refmap_pull_tests DIR . LIBS refmap_http PNG::PNG)
target_include_directories(refmap_pull_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/daemon/http)
add_dependencies(refmap_pull_tests refmap-pull)
