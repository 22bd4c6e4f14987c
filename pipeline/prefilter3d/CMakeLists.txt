# refmap_prefilter3d: the 3D Pre-Filter (thesis section 6.2.2, Algorithms 14-17, issue 7) over one
# sweep. The only library that includes PCL: its public headers do not, so the daemon and the 2D
# path do not pay PCL's compile time.
# PCL's config looks for VTK through its optional "2d" dependency (pulled in by features), and
# Debian's VTK config then fails on a missing MPI target. Nothing here draws or reads files.
set(CMAKE_DISABLE_FIND_PACKAGE_VTK TRUE)
find_package(PCL 1.13 REQUIRED COMPONENTS common filters kdtree search segmentation sample_consensus
             features registration)

add_library(refmap_prefilter3d STATIC
  prefilter3d_options.cpp
  plane_geometry.cpp
  votes3d.cpp
  outlier_rule.cpp
  organised_outlier_filter.cpp
  prefilter3d.cpp)
target_include_directories(refmap_prefilter3d PUBLIC ${PROJECT_SOURCE_DIR})
# SYSTEM: PCL's and FLANN's headers do not pass refmap's warnings.
target_include_directories(refmap_prefilter3d SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(refmap_prefilter3d PRIVATE ${PCL_DEFINITIONS})
target_link_libraries(refmap_prefilter3d PUBLIC refmap_sweep Eigen3::Eigen PRIVATE ${PCL_LIBRARIES})
refmap_strict(refmap_prefilter3d)
# GCC 12 reports a false -Warray-bounds inside Eigen's umeyama() (instantiated by PCL's ICP, an
# unaligned SSE load of a 3-vector); the header is a system one, the instantiation is ours.
set_source_files_properties(votes3d.cpp PROPERTIES COMPILE_OPTIONS -Wno-array-bounds)
