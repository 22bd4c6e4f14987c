# refmap_slam: 2D TSD-SLAM (thesis section 4.4, 6.1.5): grid, raycast, registration, editing,
# occupancy export. Depends on Eigen only; knows nothing of drivers/ or pipeline/.
add_library(refmap_slam STATIC
  tsd_grid.cpp
  tsd_edit.cpp
  map_delta.cpp
  raycast.cpp
  model_index.cpp
  correlative_search.cpp
  registration.cpp
  tsd_slam2d.cpp
  occupancy_export.cpp)
target_include_directories(refmap_slam PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_slam PUBLIC Eigen3::Eigen)
refmap_strict(refmap_slam)

# Issue 6: reflection geometry and the map update from classified objects.
foreach(source reflection.cpp map_update.cpp sight_line.cpp mirror_shadow.cpp mirror_region_shadow.cpp)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${source})
    target_sources(refmap_slam PRIVATE ${source})
  endif()
endforeach()

# Issue 7: the 3D map (OctoMap), a library of its own so the 2D path never links it.
add_subdirectory(map3d)
