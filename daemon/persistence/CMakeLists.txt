# refmap_persistence: see the headers in this folder (issue 5).
