# refmap_postfilter: the 2D Post-Filter (thesis section 6.1.3, issue 6) as a pure library: the
# history of masked scans, the object fit over it, the re-label and the three votes. No threads,
# no I/O; the lead wires it to the pipeline and the triggers.
add_library(refmap_postfilter STATIC
  postfilter_options.cpp
  history_geometry.cpp
  scan_history.cpp
  object_fit.cpp
  point_icp.cpp
  votes.cpp
  reflection_extent.cpp
  shadow_evidence.cpp
  postfilter2d.cpp
  postfilter_stage.cpp  # the pipeline stage (lead)
  map_updater.cpp)  # the map update it starts (issue 15: live, computed aside)
target_include_directories(refmap_postfilter PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_postfilter PUBLIC refmap_pipeline)
refmap_strict(refmap_postfilter)
