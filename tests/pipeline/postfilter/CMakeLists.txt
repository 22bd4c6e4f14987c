refmap_test_suite(refmap_postfilter_tests DIR . LIBS refmap_postfilter refmap_sim)
