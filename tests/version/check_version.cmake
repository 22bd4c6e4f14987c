# cmake -DPROGRAM=path -DNAME=refmapd -DEXPECTED_VERSION=x.y.z -DEXPECTED_COMMIT=... -P check_version.cmake
# `NAME --version` exits 0 and prints one line "NAME <project(VERSION)> (git <commit>, <build type>,
# <compiler>)", the version and commit as CMake configured them.
execute_process(COMMAND ${PROGRAM} --version RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
                TIMEOUT 30)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${NAME} --version exited ${rc}: ${err}")
endif()
string(REGEX REPLACE "\n$" "" line "${out}")
if(line MATCHES "\n")
  message(FATAL_ERROR "${NAME} --version printed more than one line:\n${out}")
endif()
set(expected_start "${NAME} ${EXPECTED_VERSION} (git ${EXPECTED_COMMIT}, ")
string(FIND "${line}" "${expected_start}" at)
set(rest "")
if(at EQUAL 0)
  string(LENGTH "${expected_start}" start_length)
  string(SUBSTRING "${line}" ${start_length} -1 rest)
endif()
if(NOT at EQUAL 0 OR NOT rest MATCHES "^[^,()]+, [^()]+\\)$")
  message(FATAL_ERROR "${NAME} --version printed '${line}', expected '${expected_start}<build type>, <compiler>)'")
endif()
message(STATUS "${line}")
