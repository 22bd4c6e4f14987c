// Shared by the persistence tests and the kill -9 helper: real SLAM states (a Pipeline2d over
// the bundled office-mirror scene), synthetic states whose content is a function of a
// generation number, scratch directories, and cell-by-cell map comparison.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <bit>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "daemon/persistence/checkpoint_codec.hpp"
#include "pipeline/pipeline2d.hpp"

namespace refmap::persistence::testing {

namespace fs = std::filesystem;

// A fresh directory under the temp dir, removed with the object.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name)
      : path_(fs::temp_directory_path() /
              ("refmap_persistence_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// A state whose every byte follows from `generation`: 40..79 tiles of the default grid with
// cells from a hash, a trajectory of generation % 50 entries.
inline pipeline::SlamState synthetic_state(std::uint64_t generation) {
  pipeline::SlamState s;
  s.scans = generation;
  s.pose = {0.001 * static_cast<double>(generation % 1000), -0.5, 0.25};
  std::uint64_t h = generation * 0x9E3779B97F4A7C15ull + 1;
  const auto next = [&h] {
    h ^= h << 13;
    h ^= h >> 7;
    h ^= h << 17;
    return h;
  };
  // Tiles over twice the initial extent each way, negative coordinates included: the map grows.
  const int n = 2 * ((1 << s.grid.options().size_exp) >> s.grid.tile_exp());
  const int tiles = 40 + static_cast<int>(generation % 40);
  const int cells = s.grid.tile_side() * s.grid.tile_side();
  for (int t = 0; t < tiles; ++t) {
    const int index = static_cast<int>(next() % static_cast<std::uint64_t>(n * n));
    slam::TsdCell* tile = s.grid.mutable_tile(index % n - n / 4, index / n - n / 4);
    for (int c = 0; c < cells; ++c) {
      const std::uint64_t r = next();
      tile[c].tsd = static_cast<float>(static_cast<int>(r % 2001) - 1000) / 1000.0f;
      tile[c].weight = static_cast<float>((r >> 20) % 2000) / 100.0f;
    }
  }
  for (std::uint64_t i = 0; i < generation % 50; ++i) {
    s.trajectory.push_back({i, static_cast<std::int64_t>(i) * 25'000'000, i * 25,
                            {0.01 * static_cast<double>(i), 0.0, 0.001 * static_cast<double>(i)},
                            i % 7 != 0});
  }
  return s;
}

inline nlohmann::json synthetic_objects(std::uint64_t generation) {
  return nlohmann::json::array({{{"id", generation}, {"kind", "mirror"}, {"length_m", 1.5}}});
}

// The exact bytes the kill -9 helper writes for a generation (fixed metadata: no clock).
inline std::string generation_bytes(std::uint64_t generation) {
  const pipeline::SlamState s = synthetic_state(generation);
  return encode_checkpoint(s, synthetic_objects(generation), {{"generation", generation}});
}

// Every cell of both maps bit-identical (tsd and weight), and the same tiles allocated.
inline ::testing::AssertionResult same_cells(const slam::TsdGrid& a, const slam::TsdGrid& b) {
  if (!(GridGeometry::of(a) == GridGeometry::of(b)))
    return ::testing::AssertionFailure() << "geometry differs";
  const int cells = a.tile_side() * a.tile_side();
  std::uint64_t differing = 0, tiles_differing = 0;
  const auto compare = [&](const slam::TsdGrid& x, const slam::TsdGrid& y, bool count_cells) {
    x.for_each_tile([&](int tx, int ty, const slam::TsdCell* ta) {
      const slam::TsdCell* tb = y.tile(tx, ty);
      if (tb == nullptr) {
        ++tiles_differing;
        return;
      }
      if (!count_cells) return;
      for (int c = 0; c < cells; ++c) {
        if (std::bit_cast<std::uint32_t>(ta[c].tsd) != std::bit_cast<std::uint32_t>(tb[c].tsd) ||
            std::bit_cast<std::uint32_t>(ta[c].weight) != std::bit_cast<std::uint32_t>(tb[c].weight)) {
          ++differing;
        }
      }
    });
  };
  compare(a, b, true);
  compare(b, a, false);
  if (differing == 0 && tiles_differing == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << differing << " cells and " << tiles_differing
                                       << " tile allocations differ";
}

}  // namespace refmap::persistence::testing
