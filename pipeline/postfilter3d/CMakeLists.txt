# refmap_postfilter3d: the 3D Post-Filter (thesis section 6.2.3, Algorithms 18, 19, issue 7) over
# the sweep history, and the 3D map update it drives. PCL only inside its sources (the plane fit
# and the back-projection check come from refmap_prefilter3d); its header includes neither PCL
# nor OctoMap.
set(CMAKE_DISABLE_FIND_PACKAGE_VTK TRUE)
find_package(PCL 1.13 REQUIRED COMPONENTS common search kdtree sample_consensus features)

add_library(refmap_postfilter3d STATIC
  postfilter3d_options.cpp
  sweep_history3d.cpp
  postfilter3d.cpp
  map_update3d.cpp
  known_mirrors3d.cpp
  reflection_plane.cpp)
target_include_directories(refmap_postfilter3d PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(refmap_postfilter3d SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(refmap_postfilter3d PRIVATE ${PCL_DEFINITIONS})
target_link_libraries(refmap_postfilter3d PUBLIC refmap_prefilter3d refmap_sweep refmap_map3d Eigen3::Eigen
                      PRIVATE ${PCL_LIBRARIES})
refmap_strict(refmap_postfilter3d)
