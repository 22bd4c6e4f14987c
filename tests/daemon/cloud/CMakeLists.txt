# refmap_pcd's bytes read back by PCL's own PCD reader (the independent check of the format).
set(CMAKE_DISABLE_FIND_PACKAGE_VTK TRUE)
find_package(PCL 1.13 REQUIRED COMPONENTS common io)
refmap_test_suite(refmap_pcd_tests DIR . LIBS refmap_pcd ${PCL_LIBRARIES})
target_include_directories(refmap_pcd_tests SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(refmap_pcd_tests PRIVATE ${PCL_DEFINITIONS})
