// libFuzzer target for the SCIP reply parser: arbitrary bytes, fed whole and in chunks whose
// sizes come from the input. Besides the sanitizers' checks, it asserts that chunking never
// changes what is decoded (the parser's central promise).
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/scip/reply_parser.hpp"

namespace {

using refmap::scip::ParseError;
using refmap::scip::Reply;
using refmap::scip::ReplyParser;
using refmap::scip::ReplySink;

// A compact digest of everything delivered.
struct DigestSink : ReplySink {
  std::string digest;
  void on_reply(const Reply& r) override {
    digest += r.echo;
    digest += '|';
    digest += r.status;
    if (const auto* scan = r.scan()) {
      for (const auto& step : scan->steps) {
        for (int e = 0; e < step.count; ++e) {
          digest += std::to_string(step.echo[static_cast<std::size_t>(e)].range_mm);
          digest += ',';
        }
      }
    }
    digest += '\n';
  }
  void on_error(const ParseError& e) override {
    digest += "E";
    digest += std::to_string(static_cast<int>(e.kind));
    digest += '@';
    digest += std::to_string(e.offset);
    digest += '\n';
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  // Small limits so that the oversized paths are exercised too.
  const ReplyParser::Limits limits{4096, 64};

  ReplyParser whole(limits);
  DigestSink whole_sink;
  whole.feed(bytes, whole_sink);

  ReplyParser chunked(limits);
  DigestSink chunked_sink;
  std::size_t pos = 0;
  std::size_t k = 0;
  while (pos < bytes.size()) {
    const std::size_t len = 1 + (static_cast<unsigned char>(bytes[k++ % bytes.size()]) % 97);
    chunked.feed(bytes.substr(pos, len), chunked_sink);
    pos += len;
  }
  if (whole_sink.digest != chunked_sink.digest) std::abort();
  if (whole.counters().bytes != size) std::abort();
  return 0;
}
