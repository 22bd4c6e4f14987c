# The one version source (issue 17): project(VERSION) of the top-level CMakeLists.txt, plus the
# build: the git commit, the build type and the compiler. Included at the top level, so every
# folder (version/ generates the code from these, tests/ compares against them, the package
# takes its version from PROJECT_VERSION) sees the same values.
#
# The commit is read when CMake configures: a build of later commits without a new configure
# still reports the older one (a fresh configure, as packaging does, is always right).
find_package(Git QUIET)
set(REFMAP_GIT_COMMIT "unknown")
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --abbrev=12
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                  OUTPUT_VARIABLE _refmap_describe OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE _refmap_describe_rc ERROR_QUIET)
  if(_refmap_describe_rc EQUAL 0 AND NOT _refmap_describe STREQUAL "")
    set(REFMAP_GIT_COMMIT "${_refmap_describe}")
  endif()
endif()
set(REFMAP_BUILD_TYPE "${CMAKE_BUILD_TYPE}")
if(REFMAP_BUILD_TYPE STREQUAL "")
  set(REFMAP_BUILD_TYPE "none")
endif()
set(REFMAP_COMPILER "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
message(STATUS "refmap ${PROJECT_VERSION} (git ${REFMAP_GIT_COMMIT}, ${REFMAP_BUILD_TYPE}, ${REFMAP_COMPILER})")
