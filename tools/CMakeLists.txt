add_subdirectory(sim)
# TODO(lead): unconditional once every tool has landed (the tree is being built in parallel).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/scip_dump/main.cpp)
  refmap_executable(refmap-scip-dump SOURCES scip_dump/main.cpp
                    LIBS refmap_drivers nlohmann_json::nlohmann_json Boost::program_options)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/capture/main.cpp)
  refmap_executable(refmap-capture SOURCES capture/main.cpp
                    LIBS refmap_drivers Boost::program_options)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/eval/CMakeLists.txt)
  add_subdirectory(eval)
endif()
add_subdirectory(fuzz)
if(REFMAP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
