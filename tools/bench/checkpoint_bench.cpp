// Checkpoints of large maps (issue 5): encode, decode, and the store's atomic write (write,
// fsync, rename, fsync of the directory) for synthetic maps of 256, 1024 and 4096 allocated
// tiles (4096 = the whole default 2^11 map of 32-cell tiles), plus a trajectory of an hour at
// 40 Hz. Reports the checkpoint size; the write time depends on the device's fsync.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "daemon/persistence/checkpoint_codec.hpp"
#include "daemon/persistence/checkpoint_store.hpp"

namespace {

using namespace refmap;

pipeline::SlamState large_state(int tiles) {
  pipeline::SlamState s;
  s.scans = 144'000;
  const int n = (1 << s.grid.options().size_exp) >> s.grid.tile_exp();  // the initial extent
  const int cells = s.grid.tile_side() * s.grid.tile_side();
  for (int t = 0; t < tiles; ++t) {
    // Spread over the map, as a building's floor would be.
    const int index = static_cast<int>((static_cast<long long>(t) * 2654435761LL) % (n * n));
    slam::TsdCell* tile = s.grid.mutable_tile(index % n, index / n);
    for (int c = 0; c < cells; ++c) tile[c] = {static_cast<float>((c * 37 + t) % 200) / 100.0f - 1.0f, 20.0f};
  }
  for (std::uint64_t i = 0; i < 144'000; ++i) {
    s.trajectory.push_back({i, static_cast<std::int64_t>(i) * 25'000'000, i * 25,
                            {0.01 * static_cast<double>(i % 1000), 0.0, 0.0}, true});
  }
  return s;
}

void set_counters(benchmark::State& state, const pipeline::SlamState& s, std::size_t bytes) {
  state.counters["tiles"] = static_cast<double>(s.grid.allocated_tiles());
  state.counters["MiB"] = static_cast<double>(bytes) / (1024.0 * 1024.0);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
}

void BM_Encode(benchmark::State& state) {
  const pipeline::SlamState s = large_state(static_cast<int>(state.range(0)));
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string b = persistence::encode_checkpoint(s, nlohmann::json::array(), {});
    bytes = b.size();
    benchmark::DoNotOptimize(b.data());
  }
  set_counters(state, s, bytes);
}

void BM_Decode(benchmark::State& state) {
  const pipeline::SlamState s = large_state(static_cast<int>(state.range(0)));
  const std::string b = persistence::encode_checkpoint(s, nlohmann::json::array(), {});
  for (auto _ : state) {
    auto d = persistence::decode_checkpoint(b, slam::TsdGridOptions{});
    if (!d) state.SkipWithError(d.error().message.c_str());
    benchmark::DoNotOptimize(d);
  }
  set_counters(state, s, b.size());
}

// Encode + atomic write, as the checkpointer does it.
void BM_StoreWrite(benchmark::State& state) {
  const pipeline::SlamState s = large_state(static_cast<int>(state.range(0)));
  const auto dir = std::filesystem::temp_directory_path() /
                   ("refmap-checkpoint-bench-" + std::to_string(::getpid()));
  persistence::CheckpointStore store(dir);
  std::size_t bytes = 0;
  for (auto _ : state) {
    const auto w = store.write(s, nlohmann::json::array(), {});
    if (!w) state.SkipWithError(w.error().message.c_str());
    bytes = w ? w->bytes : 0;
  }
  set_counters(state, s, bytes);
  std::filesystem::remove_all(dir);
}

BENCHMARK(BM_Encode)->Arg(256)->Arg(1024)->Arg(4096)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Decode)->Arg(256)->Arg(1024)->Arg(4096)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StoreWrite)->Arg(256)->Arg(1024)->Arg(4096)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
