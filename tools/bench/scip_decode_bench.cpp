// Decoding NE scans (1081 steps, 2 echoes with intensities) from bytes to typed scans.
// Target (issue 2): >= 20000 scans/s on one core, no allocation per scan in steady state.
#include <benchmark/benchmark.h>

#include <random>
#include <string>
#include <vector>

#include "drivers/scip/reply_encoder.hpp"
#include "drivers/scip/reply_parser.hpp"
#include "tools/bench/allocation_counter.hpp"

namespace {

using namespace refmap::scip;

// A realistic stream: ranges 0.3-30 m, intensities below 22000, a second echo on every beam.
std::string ne_stream(int scans, int echoes) {
  std::mt19937 rng(42);
  std::uniform_int_distribution<std::uint32_t> range(300, 30000), intensity(500, 22000);
  const MeasurementRequest req{Measurement::NE, 0, 1080, 1, 0, 0, ""};
  std::vector<StepEchoes> steps(1081);
  std::string out, scratch;
  for (int s = 0; s < scans; ++s) {
    for (auto& step : steps) {
      step.count = static_cast<std::uint8_t>(echoes);
      std::uint32_t r = range(rng);
      for (int e = 0; e < echoes; ++e) {
        step.echo[static_cast<std::size_t>(e)] = Echo{r, intensity(rng)};
        r += 400;
      }
    }
    append_scan_reply(out, echo_text(req), "99", static_cast<std::uint32_t>(s * 25), traits(req.kind),
                      steps, scratch);
  }
  return out;
}

struct CountingSink : ReplySink {
  std::uint64_t ranges = 0;
  void on_reply(const Reply& r) override {
    if (const Scan* s = r.scan()) ranges += s->steps[540].echo[0].range_mm;
  }
};

void BM_DecodeNeScans(benchmark::State& state) {
  const int echoes = static_cast<int>(state.range(0));
  constexpr int kScans = 64;
  const std::string stream = ne_stream(kScans, echoes);
  // Realistic chunking: TCP reads of up to 4 KiB.
  constexpr std::size_t kChunk = 4096;
  ReplyParser parser;
  CountingSink sink;
  parser.feed(stream, sink);  // warm-up: buffers reach their working size
  const std::size_t allocations_before = refmap::bench::g_allocations.load();
  std::uint64_t scans = 0;
  for (auto _ : state) {
    for (std::size_t pos = 0; pos < stream.size(); pos += kChunk) {
      parser.feed(std::string_view(stream).substr(pos, kChunk), sink);
    }
    scans += kScans;
  }
  const std::size_t allocations = refmap::bench::g_allocations.load() - allocations_before;
  benchmark::DoNotOptimize(sink.ranges);
  state.counters["scans_per_s"] = benchmark::Counter(static_cast<double>(scans), benchmark::Counter::kIsRate);
  state.counters["allocs_per_scan"] = static_cast<double>(allocations) / static_cast<double>(scans);
  state.counters["bytes_per_scan"] = static_cast<double>(stream.size()) / kScans;
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * stream.size()));
}
BENCHMARK(BM_DecodeNeScans)->Arg(1)->Arg(2)->Arg(3)->ArgName("echoes");

}  // namespace

BENCHMARK_MAIN();
