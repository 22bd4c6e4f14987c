# The Debian package (issue 17): `cmake --build build --target package` gives
# build/refmap_<version>_<arch>.deb with the binaries (/usr/bin), the unit
# (/lib/systemd/system), the configuration (/etc/refmap/refmap.yaml, a conffile), the scenes
# (/usr/share/refmap/scenes) and the docs (/usr/share/doc/refmap): the files of `cmake --install`
# (cmake/RefmapInstall.cmake), staged by CPack. docs/packaging.md.
#
# The package installs what this build tree was configured for, so it wants prefix /usr (the
# default here): paths are compiled in (refmapd's bundled scenes) and /etc follows from /usr.
set(CPACK_GENERATOR "DEB")
set(CPACK_PACKAGE_NAME "refmap")
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_PACKAGE_CONTACT "refmap team <team@refmap.invalid>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "mirror- and glass-aware laser mapping daemon for the Hokuyo UTM-30LX-EW")
string(CONCAT CPACK_PACKAGE_DESCRIPTION
       "refmapd maps with a multi-echo Hokuyo UTM-30LX-EW (SCIP 2.0): it finds mirrors and glass,\n"
       "erases mirror phantoms and keeps what lies behind glass (TSD-SLAM, Pre- and Post-Filter),\n"
       "and serves the maps over HTTP and WebSocket (Foxglove). With refmap-sim, refmap-eval,\n"
       "refmap-capture, refmap-scip-dump and refmap-pull.")
set(CPACK_DEBIAN_PACKAGE_SECTION "science")
set(CPACK_DEBIAN_FILE_NAME "DEB-DEFAULT")  # refmap_<version>_<arch>.deb
# Library dependencies from the binaries themselves (dpkg-shlibdeps); ExecReload's kill(1) is
# procps'; systemd runs the unit but the tools work without it.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "procps")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "systemd")
# Stripped, as Debian ships binaries (the build tree keeps the debug information).
set(CPACK_STRIP_FILES ON)
# Install with the packaging prefix in force (DESTDIR stages), so that the unit written at install
# time names /usr/bin/refmapd, and the absolute /etc and /lib destinations land in the package.
set(CPACK_SET_DESTDIR ON)
set(CPACK_PACKAGING_INSTALL_PREFIX "${CMAKE_INSTALL_PREFIX}")
# Maintainer scripts: systemd is told about the unit (not enabled: the scanner's address must be
# configured first), and a removed package's service is stopped. The configuration is a conffile:
# dpkg keeps the administrator's edits on upgrade and asks before replacing them.
configure_file(${PROJECT_SOURCE_DIR}/packaging/debian/conffiles.in
               ${PROJECT_BINARY_DIR}/packaging/debian/conffiles @ONLY)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    "${PROJECT_BINARY_DIR}/packaging/debian/conffiles;${PROJECT_SOURCE_DIR}/packaging/debian/postinst;${PROJECT_SOURCE_DIR}/packaging/debian/prerm;${PROJECT_SOURCE_DIR}/packaging/debian/postrm")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)

if(NOT CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  message(STATUS "refmap: install prefix ${CMAKE_INSTALL_PREFIX}; the Debian package (target "
                  "package) needs -DCMAKE_INSTALL_PREFIX=/usr and refuses to build otherwise")
endif()
# Checked when cpack runs, so that a build tree configured for another prefix gets a clear error
# instead of a package with /usr/local paths compiled in.
set(CPACK_PROJECT_CONFIG_FILE "${PROJECT_BINARY_DIR}/packaging/cpack_project_config.cmake")
file(WRITE ${CPACK_PROJECT_CONFIG_FILE}
     "if(NOT \"${CMAKE_INSTALL_PREFIX}\" STREQUAL \"/usr\")\n"
     "  message(FATAL_ERROR \"refmap's Debian package installs to /usr, but this build tree is \"\n"
     "    \"configured for ${CMAKE_INSTALL_PREFIX}: reconfigure with -DCMAKE_INSTALL_PREFIX=/usr\")\n"
     "endif()\n")
include(CPack)
