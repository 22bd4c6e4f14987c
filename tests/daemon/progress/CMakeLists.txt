# refmap_progress_tests: the progress line's text (pure) and, on real pseudo-terminals, the
# progress of refmapd --replay and refmap-eval carmen (issue 17).
refmap_test_suite(refmap_progress_tests DIR . LIBS refmap_progress util)
add_dependencies(refmap_progress_tests refmapd refmap-eval refmap-capture)
