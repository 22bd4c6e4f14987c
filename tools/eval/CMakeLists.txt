# refmap-eval: offline evaluations (issue 4): refmapd runs against refmap-sim's ground truth, and
# CARMEN logs against their reference poses; issue 7 adds the 3D mode (scene3d_eval: a run's
# map3d.bt and 3D objects against a refmap-sim3d-truth file, scored by map3d_score).
find_package(ZLIB REQUIRED)
add_library(refmap_eval_lib STATIC carmen.cpp carmen_eval.cpp alignment.cpp map_metrics.cpp
            truth_reader.cpp scene_eval.cpp object_eval.cpp scene3d_eval.cpp plot.cpp
            segment_distance.cpp)
target_include_directories(refmap_eval_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_eval_lib PUBLIC refmap_slam refmap_eval3d_lib refmap_map3d refmap_image Eigen3::Eigen
                      nlohmann_json::nlohmann_json PRIVATE ZLIB::ZLIB yaml-cpp)
refmap_strict(refmap_eval_lib)

refmap_executable(refmap-eval SOURCES main.cpp
                  LIBS refmap_eval_lib refmap_slam refmap_progress nlohmann_json::nlohmann_json
                  Boost::program_options)

# Issue 7: scoring of a 3D map and its objects against a 3D scene (pure; refmap-eval's 3D mode
# and the 3D Post-Filter's tests use it).
add_library(refmap_eval3d_lib STATIC map3d_score.cpp)
target_include_directories(refmap_eval3d_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_eval3d_lib PUBLIC refmap_sim3d Eigen3::Eigen nlohmann_json::nlohmann_json)
refmap_strict(refmap_eval3d_lib)
