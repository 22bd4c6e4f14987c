# The parser fuzz target needs clang's libFuzzer, so it is compiled with clang++ directly from
# the codec sources (pure standard C++), whatever compiler builds the rest.
find_program(REFMAP_CLANGXX NAMES clang++ clang++-14)
if(NOT REFMAP_CLANGXX)
  message(STATUS "clang++ not found: the SCIP parser fuzz target is not built")
  return()
endif()

set(fuzz_bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/scip_parser_fuzz)
add_custom_command(
  OUTPUT ${fuzz_bin}
  COMMAND ${REFMAP_CLANGXX} -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined
          -fno-sanitize-recover=undefined -I${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/scip_parser_fuzz.cpp ${REFMAP_SCIP_CODEC_SOURCES} -o ${fuzz_bin}
  DEPENDS scip_parser_fuzz.cpp ${REFMAP_SCIP_CODEC_SOURCES}
  COMMENT "Building the SCIP parser fuzz target with clang (libFuzzer + ASan + UBSan)"
  VERBATIM)
add_custom_target(scip_parser_fuzz ALL DEPENDS ${fuzz_bin})

if(REFMAP_BUILD_TESTS)
  get_filename_component(shared_dir "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)
  add_test(NAME fuzz.scip_parser
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${fuzz_bin} ${shared_dir}
                   ${CMAKE_CURRENT_SOURCE_DIR}/seeds 100000)
  set_tests_properties(fuzz.scip_parser PROPERTIES TIMEOUT 300)
endif()

# The UrgBenri .ubh parser (drivers/ubh), with the SCIP codec for its round-trip check.
set(ubh_fuzz_bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/ubh_parser_fuzz)
add_custom_command(
  OUTPUT ${ubh_fuzz_bin}
  COMMAND ${REFMAP_CLANGXX} -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined
          -fno-sanitize-recover=undefined -I${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/ubh_parser_fuzz.cpp ${REFMAP_UBH_SOURCES}
          ${REFMAP_SCIP_CODEC_SOURCES} -o ${ubh_fuzz_bin}
  DEPENDS ubh_parser_fuzz.cpp ${REFMAP_UBH_SOURCES} ${REFMAP_SCIP_CODEC_SOURCES}
  COMMENT "Building the UrgBenri parser fuzz target with clang (libFuzzer + ASan + UBSan)"
  VERBATIM)
add_custom_target(ubh_parser_fuzz ALL DEPENDS ${ubh_fuzz_bin})

if(REFMAP_BUILD_TESTS)
  add_test(NAME fuzz.ubh_parser
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${ubh_fuzz_bin} ${shared_dir}
                   ${CMAKE_CURRENT_SOURCE_DIR}/seeds_ubh 100000 "*.ubh")
  set_tests_properties(fuzz.ubh_parser PROPERTIES TIMEOUT 300)
endif()
