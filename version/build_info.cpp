#include "version/build_info.hpp"

namespace refmap::build {

namespace {

// A label value in the Prometheus text format escapes backslash, double quote and newline.
std::string label_value(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    if (c == '\\' || c == '"') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

std::string version_line(std::string_view program) {
  const BuildInfo& b = info();
  std::string line(program);
  line += ' ';
  line += b.version;
  line += " (git ";
  line += b.commit;
  line += ", ";
  line += b.build_type;
  line += ", ";
  line += b.compiler;
  line += ')';
  return line;
}

std::string prometheus_build_info() {
  const BuildInfo& b = info();
  std::string out =
      "# HELP refmap_build_info The running refmapd's version and build (always 1).\n"
      "# TYPE refmap_build_info gauge\n"
      "refmap_build_info{version=\"";
  out += label_value(b.version);
  out += "\",commit=\"";
  out += label_value(b.commit);
  out += "\",build_type=\"";
  out += label_value(b.build_type);
  out += "\",compiler=\"";
  out += label_value(b.compiler);
  out += "\"} 1\n";
  return out;
}

}  // namespace refmap::build
