# refmap_systemd: the service-manager glue (issue 5) — sd_notify, the pipeline-driven watchdog
# heartbeat, and logging to the journal or the terminal. docs/service.md.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

add_library(refmap_systemd STATIC service_notifier.cpp heartbeat_watchdog.cpp logging.cpp)
target_include_directories(refmap_systemd PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_systemd PUBLIC spdlog::spdlog Threads::Threads
                      PRIVATE PkgConfig::SYSTEMD)
refmap_strict(refmap_systemd)
