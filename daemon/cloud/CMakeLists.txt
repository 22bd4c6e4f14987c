# refmap_pcd: point clouds as PCD bytes (GET /api/v1/cloud.pcd, cloud.pcd in the output
# directory). PCL's io is compiled here only; the header does not include PCL.
set(CMAKE_DISABLE_FIND_PACKAGE_VTK TRUE)  # as pipeline/prefilter3d: nothing here draws
find_package(PCL 1.13 REQUIRED COMPONENTS common io)

add_library(refmap_pcd STATIC pcd_encoding.cpp)
target_include_directories(refmap_pcd PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(refmap_pcd SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(refmap_pcd PRIVATE ${PCL_DEFINITIONS})
target_link_libraries(refmap_pcd PRIVATE ${PCL_LIBRARIES})
refmap_strict(refmap_pcd)
