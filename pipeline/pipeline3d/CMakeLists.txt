# refmap_pipeline3d: the 3D stage threads (issue 7): sweep assembly, 3D Pre-Filter, OctoMap and
# its snapshots. PCL and OctoMap stay inside refmap_prefilter3d and refmap_map3d; this library and
# its header include neither.
add_library(refmap_pipeline3d STATIC pipeline3d.cpp pipeline3d_map.cpp pipeline3d_options.cpp)
target_include_directories(refmap_pipeline3d PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_pipeline3d PUBLIC refmap_pipeline refmap_sweep refmap_prefilter3d refmap_postfilter3d refmap_map3d
                      Eigen3::Eigen Boost::headers Threads::Threads)
refmap_strict(refmap_pipeline3d)
