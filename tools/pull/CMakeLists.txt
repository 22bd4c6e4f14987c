# refmap-pull (issue 5)
