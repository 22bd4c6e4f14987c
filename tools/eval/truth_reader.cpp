#include "tools/eval/truth_reader.hpp"

#include <algorithm>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace refmap::eval {

namespace {

// `seen_parts`: per object the stretches reached, by how (docs/simulator.md, "Seen parts").
// What the scanner saw at its own place counts as seen; what a mirror showed is kept apart.
void read_seen_parts(const nlohmann::json& doc, const std::string& path, Truth& truth) {
  if (!doc.contains("seen_parts")) return;
  try {
    auto intervals = [](const nlohmann::json& entry, const char* via, std::vector<ArcInterval>& out) {
      for (const auto& i : entry.value(via, nlohmann::json::array()))
        out.push_back({i.at(0).get<double>(), i.at(1).get<double>()});
    };
    for (const auto& entry : doc.at("seen_parts")) {
      const int index = entry.at("index").get<int>();
      if (index < 0 || static_cast<std::size_t>(index) >= truth.objects.size()) continue;
      TruthObject& obj = truth.objects[static_cast<std::size_t>(index)];
      intervals(entry, "direct", obj.seen);
      intervals(entry, "through_glass", obj.seen);
      intervals(entry, "crossed", obj.seen);
      intervals(entry, "mirrored", obj.seen_mirrored);
      obj.seen = union_of(std::move(obj.seen));
      obj.seen_mirrored = union_of(std::move(obj.seen_mirrored));
    }
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": bad seen_parts (" + e.what() + ")");
  }
  truth.has_seen_parts = true;
}

}  // namespace

Truth read_truth(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": not a complete JSON document (" + e.what() + ")");
  }
  if (doc.value("format", "") != "refmap-sim-truth") {
    throw std::runtime_error(path + ": not a refmap-sim truth file");
  }
  Truth truth;
  for (const auto& o : doc.at("objects")) {
    TruthObject obj;
    obj.index = o.at("index").get<int>();
    obj.id = o.at("id").get<std::string>();
    obj.kind = o.at("kind").get<std::string>();
    for (const auto& p : o.at("points")) obj.points.emplace_back(p.at(0).get<double>(), p.at(1).get<double>());
    truth.objects.push_back(std::move(obj));
  }
  for (const auto& scan : doc.at("scans")) {
    ++truth.scans;
    if (scan.contains("stamp_ms")) {
      const auto& pose = scan.at("pose");
      truth.pose_by_stamp.emplace(
          scan.at("stamp_ms").get<std::uint32_t>(),
          TruthPose{scan.at("t").get<double>(), {pose.at(0).get<double>(), pose.at(1).get<double>()},
                    pose.at(2).get<double>()});
    }
    // Labels and object indices run in parallel: one letter / one index per echo.
    const std::string& labels = scan.at("labels").get_ref<const std::string&>();
    const auto& objects = scan.at("objects");
    std::size_t echo = 0;
    for (std::size_t i = 0; i < labels.size(); ++i) {
      const char c = labels[i];
      if (c == ' ') continue;
      if (c == '-') {  // a beam without echo: skip its error code
        while (i + 1 < labels.size() && labels[i + 1] != ' ') ++i;
        continue;
      }
      if (echo >= objects.size()) break;
      const int index = objects[echo++].get<int>();
      if (index < 0 || static_cast<std::size_t>(index) >= truth.objects.size()) continue;
      TruthObject& obj = truth.objects[static_cast<std::size_t>(index)];
      if (c == 'r' || c == 'm' || c == 'g' || c == 's') ++obj.direct_hits;
      if (c == 't') ++obj.through_glass_hits;
    }
  }
  read_seen_parts(doc, path, truth);
  return truth;
}

std::vector<ArcInterval> union_of(std::vector<ArcInterval> intervals) {
  std::sort(intervals.begin(), intervals.end(),
            [](const ArcInterval& a, const ArcInterval& b) { return a.from < b.from; });
  std::vector<ArcInterval> out;
  for (const ArcInterval& i : intervals) {
    if (!out.empty() && i.from <= out.back().to) {
      out.back().to = std::max(out.back().to, i.to);
    } else {
      out.push_back(i);
    }
  }
  return out;
}

std::vector<TruthSegment> truth_segments(const Truth& truth, bool include_unseen) {
  std::vector<TruthSegment> segments;
  for (const auto& obj : truth.objects) {
    const bool seen = obj.direct_hits + obj.through_glass_hits > 0;
    if (!seen && !include_unseen) continue;
    SurfaceCategory category = SurfaceCategory::Wall;
    if (obj.kind == "mirror" || obj.kind == "metal") category = SurfaceCategory::Mirror;
    else if (obj.kind == "glass") category = SurfaceCategory::Glass;
    else if (obj.direct_hits == 0 && obj.through_glass_hits > 0) category = SurfaceCategory::BehindGlass;
    double arc = 0.0;  // of the segment's start along the polyline
    for (std::size_t i = 1; i < obj.points.size(); ++i) {
      TruthSegment segment{obj.index, obj.points[i - 1], obj.points[i], category, std::nullopt};
      const double length = (segment.b - segment.a).norm();
      if (truth.has_seen_parts) {
        segment.seen.emplace();
        for (const ArcInterval& part : obj.seen) {
          const double from = std::max(part.from, arc) - arc, to = std::min(part.to, arc + length) - arc;
          if (to > from) segment.seen->push_back({from, to});
        }
      }
      segments.push_back(std::move(segment));
      arc += length;
    }
  }
  return segments;
}

}  // namespace refmap::eval
