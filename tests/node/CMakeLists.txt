# Tests against the npm reference implementations (issue 17): node scripts that drive a real
# refmapd. scripts/install-node-deps.sh (run by scripts/install-deps.sh, so by ./test.sh) installs
# their packages into tests/node/node_modules; without them (or without node) the tests fail,
# they do not skip.
find_program(REFMAP_NODE node)
if(NOT REFMAP_NODE)
  set(REFMAP_NODE node)  # not found: ctest reports the test as failed
endif()

function(refmap_node_test name script)
  add_test(NAME ${name}
           COMMAND ${REFMAP_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                   ${CMAKE_CURRENT_BINARY_DIR}/${name} ${ARGN})
  set_tests_properties(${name} PROPERTIES TIMEOUT ${REFMAP_SCRIPT_TEST_TIMEOUT} LABELS node
                                           ENVIRONMENT ${REFMAP_TEST_ENVIRONMENT})
endfunction()

refmap_node_test(foxglove_client foxglove_client_test.js)
refmap_node_test(mcap_reader mcap_reader_test.js)
# refmap-capture --to-mcap of the shared .ubh recording (skips without ../shared).
refmap_node_test(capture_mcap capture_mcap_test.js ${REFMAP_SHARED_DIR})
refmap_node_test(live_page page_test.js)  # headless Chromium (docs/page.md)
# Every command line in README.md and docs/ against the binaries' --help and the scripts.
refmap_node_test(doc_commands doc_commands_test.js ${PROJECT_SOURCE_DIR})
