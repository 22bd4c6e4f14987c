# refmap-eval: offline evaluations (issue 4): refmapd runs against refmap-sim's ground truth, and
# CARMEN logs against their reference poses.
find_package(ZLIB REQUIRED)
add_library(refmap_eval_lib STATIC carmen.cpp carmen_eval.cpp alignment.cpp map_metrics.cpp
            truth_reader.cpp scene_eval.cpp object_eval.cpp)
target_include_directories(refmap_eval_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_eval_lib PUBLIC refmap_slam Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE ZLIB::ZLIB yaml-cpp)
refmap_strict(refmap_eval_lib)

refmap_executable(refmap-eval SOURCES main.cpp
                  LIBS refmap_eval_lib refmap_slam nlohmann_json::nlohmann_json
                  Boost::program_options)
