# refmap_map3d: the updatable 3D OctoMap (issue 7). OctoMap is linked here only; its headers
# stay inside the library's sources (sweep_octree.hpp is internal), so nothing that includes the
# map pays for them.
add_library(refmap_map3d STATIC occupancy_map3d.cpp sweep_octree.cpp voxel_bricks.cpp)
target_include_directories(refmap_map3d PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(refmap_map3d SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(refmap_map3d PUBLIC Eigen3::Eigen PRIVATE ${OCTOMAP_LIBRARIES})
refmap_strict(refmap_map3d)
