#include "tools/sim/truth_json.hpp"

#include <ostream>
#include <stdexcept>
#include <utility>

namespace refmap::sim::truth_json {

json pose_json(const Pose2& p) {
  return json::array({round_to(p.x, 1e-4), round_to(p.y, 1e-4), round_to(p.yaw, 1e-6)});
}

json header(std::string_view format, const std::string& source, std::uint64_t seed, bool noise,
            const ScannerConfig& sc) {
  json head;
  head["format"] = std::string(format);
  head["version"] = 1;
  head["scene"] = source;
  head["seed"] = seed;
  head["noise"] = noise;
  head["scanner"] = {{"amin", sc.amin},
                     {"amax", sc.amax},
                     {"ares", sc.ares},
                     {"afrt", sc.afrt},
                     {"scan_period", sc.scan_period_s},
                     {"min_range", sc.min_range_m},
                     {"max_range", sc.max_range_m}};
  json labels = json::object();
  for (EchoLabel l : kEchoLabels) labels[std::string(1, label_code(l))] = to_string(l);
  head["labels"] = labels;
  return head;
}

json object_json(std::size_t index, const std::string& id, const Material& material) {
  return {{"index", index},
          {"id", id},
          {"material", material.name},
          {"kind", std::string(to_string(material.kind))}};
}

TruthStream::TruthStream(const std::filesystem::path& file, std::string trailer, std::string what)
    : file_(file, std::ios::binary | std::ios::trunc),
      out_(&file_),
      trailer_(std::move(trailer)),
      what_(std::move(what)) {
  if (!file_) throw std::runtime_error(file.string() + ": cannot open truth file for writing");
}

TruthStream::TruthStream(std::ostream& out, std::string trailer, std::string what)
    : out_(&out), trailer_(std::move(trailer)), what_(std::move(what)) {}

TruthStream::~TruthStream() {
  try {
    finish();
  } catch (const std::exception&) {  // NOLINT(bugprone-empty-catch): destructors must not throw
  }
}

void TruthStream::finish() {
  if (finished_) return;
  finished_ = true;
  *out_ << trailer_;
  out_->flush();
  if (file_.is_open()) file_.close();
  if (!*out_) throw std::runtime_error(what_ + ": write failed");
}

}  // namespace refmap::sim::truth_json
