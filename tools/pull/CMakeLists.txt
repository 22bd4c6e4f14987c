# refmap-pull (issue 5): a small client of the map server, docs/api.md.
refmap_executable(refmap-pull SOURCES main.cpp
                  LIBS Boost::headers Boost::program_options nlohmann_json::nlohmann_json
                       Threads::Threads)
