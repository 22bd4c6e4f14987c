# refmap_image_tests: the RGB canvas's bitmap font (issue 17: object labels of refmap-eval --plot).
refmap_test_suite(refmap_image_tests DIR . LIBS refmap_image)
