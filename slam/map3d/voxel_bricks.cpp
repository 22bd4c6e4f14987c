#include "slam/map3d/voxel_bricks.hpp"

#include <algorithm>
#include <bit>

namespace refmap::slam3d {

namespace {

constexpr std::uint64_t pack_brick(std::uint16_t bx, std::uint16_t by, std::uint16_t bz) {
  return std::uint64_t{bx} | std::uint64_t{by} << 16 | std::uint64_t{bz} << 32;
}

constexpr unsigned gather3(unsigned bits) { return (bits & 1u) | (bits >> 2 & 2u) | (bits >> 4 & 4u); }

std::uint64_t spread16(std::uint64_t v) {  // 16 bits to every third of 48
  v &= 0xFFFF;
  v = (v | v << 16) & 0x0000FF0000FFull;
  v = (v | v << 8) & 0x00F00F00F00Full;
  v = (v | v << 4) & 0x0C30C30C30C3ull;
  v = (v | v << 2) & 0x249249249249ull;
  return v;
}

constexpr std::size_t kInitialSlots = 4096;

}  // namespace

std::uint64_t VoxelBricks::morton(std::uint16_t bx, std::uint16_t by, std::uint16_t bz) {
  return spread16(bx) | spread16(by) << 1 | spread16(bz) << 2;
}

VoxelKey VoxelBricks::Brick::key(unsigned bit) const {
  const auto at = [](std::uint16_t brick, unsigned low) {
    return static_cast<std::uint16_t>(brick << kBrickBits | low);
  };
  return {at(bx, gather3(bit)), at(by, gather3(bit >> 1)), at(bz, gather3(bit >> 2))};
}

void VoxelBricks::clear() {
  bricks_.clear();
  if (slots_.empty()) {
    slots_.assign(kInitialSlots, -1);
    slot_keys_.assign(kInitialSlots, 0);
  } else {
    std::fill(slots_.begin(), slots_.end(), -1);
  }
  last_packed_ = ~std::uint64_t{0};
  last_index_ = 0;
}

std::size_t VoxelBricks::slot_of(std::uint64_t packed) const {
  const unsigned shift = 64u - static_cast<unsigned>(std::countr_zero(slots_.size()));
  std::size_t slot = static_cast<std::size_t>((packed * 0x9E3779B97F4A7C15ull) >> shift);
  const std::size_t mask = slots_.size() - 1;
  while (slots_[slot] >= 0 && slot_keys_[slot] != packed) slot = (slot + 1) & mask;
  return slot;
}

void VoxelBricks::grow() {
  slots_.assign(slots_.size() * 2, -1);
  slot_keys_.assign(slots_.size(), 0);
  for (std::size_t i = 0; i < bricks_.size(); ++i) {
    const Brick& b = bricks_[i];
    const std::uint64_t packed = pack_brick(b.bx, b.by, b.bz);
    const std::size_t slot = slot_of(packed);
    slots_[slot] = static_cast<std::int32_t>(i);
    slot_keys_[slot] = packed;
  }
}

void VoxelBricks::find_or_add(std::uint64_t packed) {
  if (slots_.empty()) clear();
  std::size_t slot = slot_of(packed);
  if (slots_[slot] < 0) {
    if (2 * (bricks_.size() + 1) > slots_.size()) {  // keep the load at most one half
      grow();
      slot = slot_of(packed);
    }
    Brick& b = bricks_.emplace_back();
    b.bx = static_cast<std::uint16_t>(packed);
    b.by = static_cast<std::uint16_t>(packed >> 16);
    b.bz = static_cast<std::uint16_t>(packed >> 32);
    slots_[slot] = static_cast<std::int32_t>(bricks_.size() - 1);
    slot_keys_[slot] = packed;
  }
  last_packed_ = packed;
  last_index_ = static_cast<std::size_t>(slots_[slot]);
}

bool VoxelBricks::test(const VoxelKey& k, VoxelPlane plane) const {
  if (slots_.empty()) return false;
  const std::size_t slot = slot_of(pack(k));
  if (slots_[slot] < 0) return false;
  const unsigned bit = bit_of(k);
  const auto& words = bricks_[static_cast<std::size_t>(slots_[slot])].plane(plane);
  return (words[bit >> 6] >> (bit & 63u) & 1u) != 0;
}

void VoxelBricks::finish() {
  for (Brick& b : bricks_) {
    b.morton = morton(b.bx, b.by, b.bz);
    auto& miss = b.planes[static_cast<std::size_t>(VoxelPlane::miss)];
    const auto& hit = b.planes[static_cast<std::size_t>(VoxelPlane::hit)];
    for (std::size_t w = 0; w < kWords; ++w) miss[w] &= ~hit[w];
  }
  // A brick holding only end points past max range changes nothing: it must not reach the tree.
  std::erase_if(bricks_, [](const Brick& b) {
    const auto empty = [&](VoxelPlane p) {
      return std::all_of(b.plane(p).begin(), b.plane(p).end(), [](std::uint64_t w) { return w == 0; });
    };
    return empty(VoxelPlane::miss) && empty(VoxelPlane::hit);
  });
  std::sort(bricks_.begin(), bricks_.end(), [](const Brick& a, const Brick& b) { return a.morton < b.morton; });
  // Re-index the slots for test() after the sort.
  std::fill(slots_.begin(), slots_.end(), -1);
  for (std::size_t i = 0; i < bricks_.size(); ++i) {
    const Brick& b = bricks_[i];
    const std::uint64_t packed = pack_brick(b.bx, b.by, b.bz);
    const std::size_t slot = slot_of(packed);
    slots_[slot] = static_cast<std::int32_t>(i);
    slot_keys_[slot] = packed;
  }
  last_packed_ = ~std::uint64_t{0};
  last_index_ = 0;
}

std::size_t VoxelBricks::count(VoxelPlane plane) const {
  std::size_t n = 0;
  for (const Brick& b : bricks_)
    for (std::uint64_t w : b.plane(plane)) n += static_cast<std::size_t>(std::popcount(w));
  return n;
}

}  // namespace refmap::slam3d
