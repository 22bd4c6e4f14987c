# refmap_systemd: see the headers in this folder (issue 5).
