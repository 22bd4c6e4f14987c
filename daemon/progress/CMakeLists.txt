# refmap_progress (issue 17): the progress line of long replays and evaluations. The pure part
# (rate, ETA, the line's text from a clock value) and a thin terminal writer (only when stderr is
# a terminal). No logging, no other refmap library: refmapd, refmap-eval and refmap-capture use it.
add_library(refmap_progress STATIC progress_meter.cpp terminal_progress.cpp)
target_include_directories(refmap_progress PUBLIC ${PROJECT_SOURCE_DIR})
refmap_strict(refmap_progress)
