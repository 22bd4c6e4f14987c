// The voxels one sweep touches, as bit masks over 8 x 8 x 8 bricks of the finest voxels: the
// cheap replacement for OctoMap's hash sets of keys (one heap node per key: about half of the
// ~2 s OctoMap took per 130000-beam sweep, docs/map3d.md). A brick is the subtree of one tree node 3 levels above the
// leaves, and its 512 bits are in Morton order in the tree's own child order, so the subtree of a
// node 2 levels above the leaves is one 64-bit word and of a node 1 level above one byte.
//
// Pure and OctoMap-free: keys are three 16-bit voxel indices (OctoMap's OcTreeKey). Storage is
// kept between sweeps: once sized, a sweep of the same extent allocates nothing.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace refmap::slam3d {

struct VoxelKey {
  std::uint16_t x = 0, y = 0, z = 0;
  friend bool operator==(const VoxelKey&, const VoxelKey&) = default;
};

// What a sweep does to a voxel: a miss (a beam passed), a hit (a beam ended there) or nothing.
// "seen" marks end points already taken, so each end voxel casts one ray (OctoMap's
// discretisation).
enum class VoxelPlane : std::uint8_t { miss = 0, hit = 1, seen = 2 };

class VoxelBricks {
 public:
  static constexpr unsigned kBrickBits = 3;  // 8 voxels a side
  static constexpr std::size_t kWords = 8;   // 512 bits

  struct Brick {
    std::uint16_t bx = 0, by = 0, bz = 0;  // brick coordinates: key >> 3
    std::uint64_t morton = 0;              // of (bx, by, bz), x in the lowest bit
    std::array<std::array<std::uint64_t, kWords>, 3> planes{};  // indexed by VoxelPlane

    const std::array<std::uint64_t, kWords>& plane(VoxelPlane p) const { return planes[static_cast<std::size_t>(p)]; }
    // The key of bit i (0..511) of this brick.
    VoxelKey key(unsigned bit) const;
  };

  // Bit index of a key inside its brick: Morton order, x lowest, coarsest level highest.
  static unsigned bit_of(const VoxelKey& k) {
    return spread3(k.x & 7u) | spread3(k.y & 7u) << 1 | spread3(k.z & 7u) << 2;
  }
  static std::uint64_t morton(std::uint16_t bx, std::uint16_t by, std::uint16_t bz);

  // Forgets the last sweep, keeps the storage.
  void clear();
  // Sets the key's bit in a plane; true when it was not set before. Marking is between clear()
  // and finish().
  bool mark(const VoxelKey& k, VoxelPlane plane) {
    const std::uint64_t packed = pack(k);
    if (packed != last_packed_) find_or_add(packed);
    std::uint64_t& word = bricks_[last_index_].planes[static_cast<std::size_t>(plane)][bit_of(k) >> 6];
    const std::uint64_t m = std::uint64_t{1} << (bit_of(k) & 63u);
    const bool fresh = (word & m) == 0;
    word |= m;
    return fresh;
  }
  // Marks a run of keys (anything indexable as k[0], k[1], k[2], e.g. OctoMap's KeyRay): the
  // inner loop of every ray, kept to a brick compare, two table look-ups and an OR.
  template <class Keys>
  void mark_all(const Keys& keys, VoxelPlane plane) {
    std::uint64_t* words = nullptr;
    std::uint64_t current = ~std::uint64_t{0};
    for (const auto& k : keys) {
      const VoxelKey key{k[0], k[1], k[2]};
      const std::uint64_t packed = pack(key);
      if (packed != current) {
        if (packed != last_packed_) find_or_add(packed);
        current = packed;
        words = bricks_[last_index_].planes[static_cast<std::size_t>(plane)].data();
      }
      const unsigned bit = bit_of(key);
      words[bit >> 6] |= std::uint64_t{1} << (bit & 63u);
    }
  }
  bool test(const VoxelKey& k, VoxelPlane plane) const;
  // End of a sweep: a voxel both hit and passed is a hit (OctoMap's rule: occupied wins), and the
  // bricks are sorted in Morton order so a tree walk meets each subtree's bricks in one run.
  void finish();

  std::span<const Brick> bricks() const { return bricks_; }
  std::size_t count(VoxelPlane plane) const;

 private:
  static constexpr unsigned spread3(unsigned b) { return (b & 1u) | (b & 2u) << 2 | (b & 4u) << 4; }
  static constexpr std::uint64_t pack(const VoxelKey& k) {  // the brick's coordinates
    return std::uint64_t{static_cast<std::uint16_t>(k.x >> kBrickBits)} |
           std::uint64_t{static_cast<std::uint16_t>(k.y >> kBrickBits)} << 16 |
           std::uint64_t{static_cast<std::uint16_t>(k.z >> kBrickBits)} << 32;
  }
  std::size_t slot_of(std::uint64_t packed) const;
  // Makes the brick of `packed` the current one (last_index_), adding it when new.
  void find_or_add(std::uint64_t packed);
  void grow();

  std::vector<Brick> bricks_;
  std::vector<std::int32_t> slots_;  // open addressing, -1 empty; index into bricks_
  std::vector<std::uint64_t> slot_keys_;
  std::uint64_t last_packed_ = ~std::uint64_t{0};  // consecutive voxels of a ray share a brick
  std::size_t last_index_ = 0;
};

}  // namespace refmap::slam3d
