find_package(PNG REQUIRED)
refmap_test_suite(refmap_http_tests DIR . LIBS refmap_http refmap_pipeline refmap_sim PNG::PNG yaml-cpp)
# The build the status and /metrics report, as CMake knows it (cmake/RefmapVersion.cmake). On
# the one file that checks it: the commit changes with every commit, and a definition on the
# whole target would make every commit recompile all of it.
set_source_files_properties(api_server_test.cpp PROPERTIES COMPILE_DEFINITIONS
  "REFMAP_PROJECT_VERSION=\"${PROJECT_VERSION}\";REFMAP_GIT_COMMIT=\"${REFMAP_GIT_COMMIT}\";REFMAP_BUILD_TYPE=\"${REFMAP_BUILD_TYPE}\";REFMAP_COMPILER=\"${REFMAP_COMPILER}\"")
