# Strict, per-target warnings (not global flags, so third-party headers stay quiet).
function(refmap_strict target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wcast-align -Wunused -Woverloaded-virtual)
  if(REFMAP_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# refmap_test_target(target): what every test executable gets on top of refmap_strict.
function(refmap_test_target target)
  refmap_strict(${target})
  target_compile_options(${target} PRIVATE ${REFMAP_TEST_COMPILE_OPTIONS})
endfunction()

# refmap_executable(name SOURCES ... LIBS ...): a thin front end over the libraries.
function(refmap_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  # Every binary answers --version from the one version source (version/).
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} refmap_version)
  refmap_strict(${name})
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()
