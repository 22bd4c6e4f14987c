# refmap_image: 8-bit PNG encoding (libpng) and an RGB canvas to draw on. Pure: pixels in, bytes
# out (a tiny bitmap font for labels). Used by the map server (map.png, overlays) and by refmap-eval --plot.
find_package(PNG REQUIRED)
add_library(refmap_image STATIC png.cpp rgb_canvas.cpp bitmap_font.cpp)
target_include_directories(refmap_image PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(refmap_image PUBLIC Eigen3::Eigen PRIVATE PNG::PNG)
refmap_strict(refmap_image)
