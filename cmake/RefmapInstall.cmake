# What `cmake --install` puts where, besides the binaries (refmap_executable installs those to
# ${CMAKE_INSTALL_BINDIR}): the systemd unit, the configuration and the bundled scenes
# (docs/service.md). Included by the top-level CMakeLists.txt after every subdirectory.
include(GNUInstallDirs)

# A destination that follows `cmake --install --prefix P` when it lies under the prefix (kept
# relative), and stays absolute where GNUInstallDirs put it elsewhere (prefix /usr: /etc).
function(refmap_install_destination out relative full)
  if(full STREQUAL "${CMAKE_INSTALL_PREFIX}/${relative}")
    set(${out} "${relative}" PARENT_SCOPE)
  else()
    set(${out} "${full}" PARENT_SCOPE)
  endif()
endfunction()

# The unit: <prefix>/lib/systemd/system (systemd reads /usr/lib/systemd/system and
# /usr/local/lib/systemd/system). Distribution packaging sets this to the directory
# `pkg-config --variable=systemdsystemunitdir systemd` names.
# Empty (the default): systemd's own unit directory (`pkg-config --variable=systemdsystemunitdir
# systemd`, /lib/systemd/system on Debian 12) with prefix /usr, as the Debian package wants;
# lib/systemd/system under any other prefix.
set(REFMAP_SYSTEMD_UNIT_DIR "" CACHE STRING
    "Where the systemd unit goes: relative to the install prefix, or absolute (empty: automatic)")
set(REFMAP_UNIT_DESTINATION "${REFMAP_SYSTEMD_UNIT_DIR}")
if(REFMAP_UNIT_DESTINATION STREQUAL "")
  set(REFMAP_UNIT_DESTINATION "lib/systemd/system")
  if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
    find_package(PkgConfig QUIET)
    if(PKG_CONFIG_FOUND)
      pkg_get_variable(_refmap_systemd_unit_dir systemd systemdsystemunitdir)
      if(_refmap_systemd_unit_dir)
        set(REFMAP_UNIT_DESTINATION "${_refmap_systemd_unit_dir}")
      endif()
    endif()
  endif()
endif()
set(REFMAP_KILL_PROGRAM "/bin/kill" CACHE FILEPATH "kill(1) for the unit's ExecReload= (absolute)")
# Unit, configuration, scenes and docs form one install component, so they can be installed
# (or tested) without the binaries: cmake --install build --component refmap-service.
set(REFMAP_SERVICE_COMPONENT "refmap-service")

refmap_install_destination(REFMAP_CONFIG_INSTALL_DESTINATION "${CMAKE_INSTALL_SYSCONFDIR}/refmap"
                           "${CMAKE_INSTALL_FULL_SYSCONFDIR}/refmap")
set(REFMAP_SCENES_INSTALL_DESTINATION "${CMAKE_INSTALL_DATADIR}/refmap/scenes")
# Absolute, for the code: where an installed refmapd finds the bundled scenes (sim mode), e.g.
# target_compile_definitions(refmapd PRIVATE REFMAP_SCENES_INSTALL_DIR="${REFMAP_SCENES_INSTALL_DIR}")
set(REFMAP_SCENES_INSTALL_DIR "${CMAKE_INSTALL_FULL_DATADIR}/refmap/scenes")
set(REFMAP_CONFIG_INSTALL_DIR "${CMAKE_INSTALL_FULL_SYSCONFDIR}/refmap")

# systemd's ConfigurationDirectory=refmap is /etc/refmap whatever the prefix; so is refmapd's
# default --config.
if(NOT REFMAP_CONFIG_INSTALL_DIR STREQUAL "/etc/refmap")
  message(STATUS "refmap: configuration installs to ${REFMAP_CONFIG_INSTALL_DIR}; the service reads "
                 "/etc/refmap/refmap.yaml (use --prefix /usr or -DCMAKE_INSTALL_SYSCONFDIR=/etc)")
endif()

# --- The unit -------------------------------------------------------------------------------
set(_refmap_unit_template "${PROJECT_SOURCE_DIR}/systemd/refmapd.service.in")

# A copy for the build tree, pointing at build/bin: `systemd-analyze verify` checks that
# ExecStart's binary exists (tests/daemon/systemd), and it can be tried with systemd-run.
set(REFMAP_UNIT_BINDIR "${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
set(REFMAP_DOC_DIR "${PROJECT_SOURCE_DIR}/docs")
set(REFMAP_BUILD_TREE_UNIT "${PROJECT_BINARY_DIR}/systemd/build-tree/refmapd.service")
configure_file(${_refmap_unit_template} ${REFMAP_BUILD_TREE_UNIT} @ONLY)

# The installed unit is written at install time, so its paths follow `--prefix`: configured
# with the prefix in force then (DESTDIR, a staging root, is not part of them), into a
# directory of that prefix's own, so installs to two prefixes at once do not mix.
foreach(var BINDIR DOCDIR)
  if(IS_ABSOLUTE "${CMAKE_INSTALL_${var}}")
    set(_refmap_${var} "${CMAKE_INSTALL_${var}}")
  else()
    set(_refmap_${var} "\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_${var}}")
  endif()
endforeach()
if(IS_ABSOLUTE "${REFMAP_UNIT_DESTINATION}")
  set(_refmap_unit_dir "${REFMAP_UNIT_DESTINATION}")
else()
  set(_refmap_unit_dir "\${CMAKE_INSTALL_PREFIX}/${REFMAP_UNIT_DESTINATION}")
endif()
install(CODE "
  set(REFMAP_UNIT_BINDIR \"${_refmap_BINDIR}\")
  set(REFMAP_DOC_DIR \"${_refmap_DOCDIR}\")
  set(REFMAP_KILL_PROGRAM \"${REFMAP_KILL_PROGRAM}\")
  string(MD5 _refmap_prefix_hash \"\${CMAKE_INSTALL_PREFIX}\")
  set(_refmap_unit \"${PROJECT_BINARY_DIR}/systemd/install/\${_refmap_prefix_hash}/refmapd.service\")
  configure_file(\"${_refmap_unit_template}\" \"\${_refmap_unit}\" @ONLY)
  file(INSTALL DESTINATION \"${_refmap_unit_dir}\" TYPE FILE FILES \"\${_refmap_unit}\")
" COMPONENT ${REFMAP_SERVICE_COMPONENT})

# --- Configuration, scenes, documentation ---------------------------------------------------
install(FILES ${PROJECT_SOURCE_DIR}/config/refmap.yaml DESTINATION ${REFMAP_CONFIG_INSTALL_DESTINATION}
        COMPONENT ${REFMAP_SERVICE_COMPONENT})
file(GLOB _refmap_scenes CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/scenes/*.yaml)
install(FILES ${_refmap_scenes} DESTINATION ${REFMAP_SCENES_INSTALL_DESTINATION}
        COMPONENT ${REFMAP_SERVICE_COMPONENT})
option(REFMAP_INSTALL_DOCS "Install docs/*.md to the documentation directory" ON)
if(REFMAP_INSTALL_DOCS)
  file(GLOB _refmap_docs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/docs/*.md)
  install(FILES ${_refmap_docs} DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT ${REFMAP_SERVICE_COMPONENT})
endif()

# The suite in tests/daemon/systemd checks that the files land where these say (it was defined
# before this file was included).
if(TARGET refmap_systemd_tests)
  target_compile_definitions(refmap_systemd_tests PRIVATE
    REFMAP_INSTALL_RULES=1
    REFMAP_BUILD_TREE_UNIT="${REFMAP_BUILD_TREE_UNIT}"
    REFMAP_SERVICE_COMPONENT="${REFMAP_SERVICE_COMPONENT}"
    REFMAP_UNIT_DESTINATION="${REFMAP_UNIT_DESTINATION}"
    REFMAP_CONFIG_DESTINATION="${REFMAP_CONFIG_INSTALL_DESTINATION}"
    REFMAP_SCENES_DESTINATION="${REFMAP_SCENES_INSTALL_DESTINATION}"
    REFMAP_BINDIR_DESTINATION="${CMAKE_INSTALL_BINDIR}"
    REFMAP_KILL_PROGRAM="${REFMAP_KILL_PROGRAM}")
endif()
