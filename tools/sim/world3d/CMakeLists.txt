# refmap-sim's 3D world (issue 7): 3D scenes, the spun scanner's rig, a multi-echo ray tracer on
# planar polygons, 3D ground truth, and the ScanRenderer that lets the SCIP server serve it.
add_library(refmap_sim3d STATIC
  scene3d.cpp
  polygon_bvh.cpp
  raytracer3d.cpp
  truth3d.cpp
  motor_rig_angle.cpp)
target_include_directories(refmap_sim3d PUBLIC ${PROJECT_SOURCE_DIR})
# refmap_sim: materials, scanner, trajectory, labels, noise; refmap_sim_server: ScanRenderer.
target_link_libraries(refmap_sim3d PUBLIC refmap_sim refmap_sim_server yaml-cpp
                                          nlohmann_json::nlohmann_json)
refmap_strict(refmap_sim3d)
