# refmap_http: see the headers in this folder (issue 5).
