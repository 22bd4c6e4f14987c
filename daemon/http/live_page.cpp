#include "daemon/http/live_page.hpp"

namespace refmap::daemon::http {

std::optional<PageFile> live_page_file(std::string_view path) {
  struct Entry {
    std::string_view path, file, content_type;
  };
  static constexpr Entry kFiles[] = {
      {"/", "index.html", "text/html; charset=utf-8"},
      {"/refmap.js", "refmap.js", "text/javascript; charset=utf-8"},
      {"/refmap.css", "refmap.css", "text/css; charset=utf-8"},
  };
  for (const Entry& e : kFiles) {
    if (e.path == path) return PageFile{e.content_type, embedded_page_file(e.file)};
  }
  return std::nullopt;
}

}  // namespace refmap::daemon::http
