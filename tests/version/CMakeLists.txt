# Every installed binary answers --version with the CMake project's version and the commit
# CMake configured from (cmake/RefmapVersion.cmake); the expected values come from CMake here.
foreach(program refmapd refmap-sim refmap-eval refmap-capture refmap-scip-dump refmap-pull)
  add_test(NAME version.${program}
           COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:${program}> -DNAME=${program}
                   -DEXPECTED_VERSION=${PROJECT_VERSION} -DEXPECTED_COMMIT=${REFMAP_GIT_COMMIT}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_version.cmake)
endforeach()
