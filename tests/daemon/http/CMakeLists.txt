find_package(PNG REQUIRED)
refmap_test_suite(refmap_http_tests DIR . LIBS refmap_http refmap_pipeline refmap_sim PNG::PNG yaml-cpp)
