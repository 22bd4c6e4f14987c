// VoxelBricks against known answers: a brick's bit order is OctoMap's child order (its
// computeChildIdx, level by level), hits win over misses, and bricks come out in Morton order.
#include <gtest/gtest.h>

#include <octomap/OcTreeKey.h>

#include <set>
#include <tuple>

#include "slam/map3d/voxel_bricks.hpp"

namespace refmap::slam3d {
namespace {

TEST(VoxelBricks, BitOrderIsOctoMapsChildOrderLevelByLevel) {
  // Bit = child index 3 levels above the leaves * 64 + 2 levels above * 8 + 1 level above.
  for (std::uint16_t x = 0; x < 8; ++x)
    for (std::uint16_t y = 0; y < 8; ++y)
      for (std::uint16_t z = 0; z < 8; ++z) {
        const VoxelKey k{static_cast<std::uint16_t>(32768 + x), static_cast<std::uint16_t>(100 + y),
                         static_cast<std::uint16_t>(8 * 7 + z)};
        const octomap::OcTreeKey o(k.x, k.y, k.z);
        const unsigned expected =
            octomap::computeChildIdx(o, 2) * 64u + octomap::computeChildIdx(o, 1) * 8u + octomap::computeChildIdx(o, 0);
        ASSERT_EQ(VoxelBricks::bit_of(k), expected);
      }
  VoxelBricks::Brick b;
  b.bx = 4096;
  b.by = 12;
  b.bz = 7;
  EXPECT_EQ(b.key(0), (VoxelKey{32768, 96, 56}));
  EXPECT_EQ(b.key(511), (VoxelKey{32775, 103, 63}));
  EXPECT_EQ(b.key(1 + 2 + 4), (VoxelKey{32769, 97, 57}));  // one step along each axis
  EXPECT_EQ(b.key(64), (VoxelKey{32772, 96, 56}));         // next child 3 levels up: x + 4
}

TEST(VoxelBricks, MortonCodeInterleavesXLowest) {
  EXPECT_EQ(VoxelBricks::morton(1, 0, 0), 1u);
  EXPECT_EQ(VoxelBricks::morton(0, 1, 0), 2u);
  EXPECT_EQ(VoxelBricks::morton(0, 0, 1), 4u);
  EXPECT_EQ(VoxelBricks::morton(2, 0, 0), 8u);
  EXPECT_EQ(VoxelBricks::morton(0xFFFF, 0xFFFF, 0xFFFF), (std::uint64_t{1} << 48) - 1);
}

TEST(VoxelBricks, MarksOnceAndHitsWinOverMisses) {
  VoxelBricks v;
  v.clear();
  const VoxelKey a{100, 200, 300}, b{101, 200, 300}, far{9000, 9000, 9000};
  EXPECT_TRUE(v.mark(a, VoxelPlane::miss));
  EXPECT_FALSE(v.mark(a, VoxelPlane::miss));
  EXPECT_TRUE(v.mark(b, VoxelPlane::miss));
  EXPECT_TRUE(v.mark(b, VoxelPlane::hit));
  EXPECT_TRUE(v.mark(far, VoxelPlane::seen));  // only seen: no update, no brick in the result
  v.finish();
  EXPECT_TRUE(v.test(a, VoxelPlane::miss));
  EXPECT_FALSE(v.test(b, VoxelPlane::miss));
  EXPECT_TRUE(v.test(b, VoxelPlane::hit));
  EXPECT_EQ(v.count(VoxelPlane::miss), 1u);
  EXPECT_EQ(v.count(VoxelPlane::hit), 1u);
  EXPECT_EQ(v.bricks().size(), 1u);
  v.clear();
  EXPECT_TRUE(v.bricks().empty());
  EXPECT_FALSE(v.test(a, VoxelPlane::miss));
}

TEST(VoxelBricks, ManyBricksComeOutInMortonOrderWithEveryKey) {
  VoxelBricks v;
  v.clear();
  std::set<std::tuple<int, int, int>> keys;
  std::uint32_t state = 12345;  // a fixed LCG: deterministic scatter over 10000 bricks' worth
  for (int i = 0; i < 20000; ++i) {
    state = state * 1664525u + 1013904223u;
    const VoxelKey k{static_cast<std::uint16_t>(30000 + (state >> 8) % 2000), static_cast<std::uint16_t>(31000 + (state >> 4) % 500),
                     static_cast<std::uint16_t>(32000 + state % 300)};
    v.mark(k, VoxelPlane::hit);
    keys.emplace(k.x, k.y, k.z);
  }
  v.finish();
  EXPECT_EQ(v.count(VoxelPlane::hit), keys.size());
  std::set<std::tuple<int, int, int>> back;
  std::uint64_t previous = 0;
  for (const VoxelBricks::Brick& b : v.bricks()) {
    EXPECT_GE(b.morton, previous);
    previous = b.morton;
    for (unsigned bit = 0; bit < 512; ++bit)
      if (b.plane(VoxelPlane::hit)[bit >> 6] >> (bit & 63u) & 1u) {
        const VoxelKey k = b.key(bit);
        back.emplace(k.x, k.y, k.z);
      }
  }
  EXPECT_EQ(back, keys);
}

}  // namespace
}  // namespace refmap::slam3d
