# refmap_pipeline: the per-scan stages (2D Pre-Filter, issue 4) and the pipeline primitives.
add_library(refmap_pipeline STATIC
  latency_histogram.cpp
  line_fit.cpp
  line_extraction.cpp
  sector.cpp
  prefilter2d_options.cpp
  prefilter2d.cpp
  scan_conversion.cpp
  pipeline2d.cpp)
target_include_directories(refmap_pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_pipeline PUBLIC refmap_slam refmap_scip_codec Eigen3::Eigen Boost::headers Threads::Threads)
refmap_strict(refmap_pipeline)
