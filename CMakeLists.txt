cmake_minimum_required(VERSION 3.25)
project(refmap VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(REFMAP_WERROR "Treat warnings as errors (on in CI builds)" OFF)
option(REFMAP_BUILD_TESTS "Build the test suite" ON)
option(REFMAP_BUILD_BENCH "Build the benchmarks in tools/bench" ON)
option(REFMAP_BUILD_FUZZ "Build the libFuzzer targets in tools/fuzz (needs clang)" ON)
# Sanitizer builds run every test several times slower (scripts/sanitize.sh sets 5).
set(REFMAP_TEST_TIMEOUT_SCALE 1 CACHE STRING "Factor on every test's timeout")
# Compile options of the test executables only, after the global flags (scripts/sanitize.sh:
# -fno-sanitize=undefined, so UBSan instruments the product and not the test code).
set(REFMAP_TEST_COMPILE_OPTIONS "" CACHE STRING "Extra compile options of the test executables")

# Every executable lands in build/bin so scripts and tests find them in one place.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

include(cmake/RefmapTargets.cmake)
include(GNUInstallDirs)
include(cmake/RefmapVersion.cmake)

find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(octomap 1.9 REQUIRED)  # the 3D map only (slam/map3d)

if(REFMAP_BUILD_TESTS)
  enable_testing()  # before the folders: tools/fuzz adds its bounded fuzz run as a test
endif()

add_subdirectory(version)   # --version, status and /metrics build info: refmap_version
add_subdirectory(drivers)
add_subdirectory(slam)      # maps and registration; knows nothing of drivers or pipeline
add_subdirectory(pipeline)  # stages, filters, rings; uses drivers' scan types and slam
add_subdirectory(daemon)    # wiring, outputs, refmapd
add_subdirectory(tools)

if(REFMAP_BUILD_TESTS)
  add_subdirectory(tests)
endif()

# Unit, configuration and scenes for `cmake --install` (docs/service.md).
if(EXISTS ${PROJECT_SOURCE_DIR}/cmake/RefmapInstall.cmake)
  include(cmake/RefmapInstall.cmake)
  # The same files as a Debian package: cmake --build build --target package (docs/packaging.md).
  include(cmake/RefmapPackage.cmake)
endif()
