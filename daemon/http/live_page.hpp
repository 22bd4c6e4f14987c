// The live page refmapd serves at GET / (docs/page.md): HTML, JavaScript and CSS from
// daemon/http/page/, compiled into the binary (cmake/EmbedText.cmake): no file and no CDN at run
// time. Pure.
#pragma once

#include <optional>
#include <string_view>

namespace refmap::daemon::http {

struct PageFile {
  std::string_view content_type;
  std::string_view body;
};

// The file served at `path` ("/", "/refmap.js", "/refmap.css"), or nullopt.
std::optional<PageFile> live_page_file(std::string_view path);

// The embedded text of a file of daemon/http/page/ ("index.html"), empty when there is none
// (generated source).
std::string_view embedded_page_file(std::string_view file_name);

}  // namespace refmap::daemon::http
