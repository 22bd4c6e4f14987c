# refmap_pipeline: the per-scan stages (2D Pre-Filter, issue 4) and the pipeline primitives.
add_library(refmap_pipeline STATIC
  latency_histogram.cpp
  line_fit.cpp
  line_extraction.cpp
  sector.cpp
  prefilter2d_options.cpp
  prefilter2d.cpp
  scan_conversion.cpp
  scan_deskew.cpp
  pipeline2d.cpp
  pipeline2d_edits.cpp
  known_objects.cpp
  trajectory_tum.cpp)
target_include_directories(refmap_pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_pipeline PUBLIC refmap_slam refmap_scip_codec Eigen3::Eigen Boost::headers Threads::Threads)
refmap_strict(refmap_pipeline)

# Issue 6: the Loop-Closure trigger.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/loop_closure.cpp)
  target_sources(refmap_pipeline PRIVATE loop_closure.cpp)
endif()

# The Post-Filter (issue 6): its own library over the pipeline's types.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/postfilter/CMakeLists.txt)
  add_subdirectory(postfilter)
endif()

# Issue 7: sweep assembly of the spun scanner (pure geometry; no PCL here).
add_library(refmap_sweep STATIC sweep/rig_angle_track.cpp sweep/sweep_assembler.cpp)
target_include_directories(refmap_sweep PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_sweep PUBLIC Eigen3::Eigen Boost::headers)
refmap_strict(refmap_sweep)

# Issue 7: the 3D Pre-Filter (PCL only here).
add_subdirectory(prefilter3d)
add_subdirectory(pipeline3d)
add_subdirectory(postfilter3d)
