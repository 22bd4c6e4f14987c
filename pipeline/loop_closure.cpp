#include "pipeline/loop_closure.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace refmap::pipeline {

namespace {

double box_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

// splitmix64's finaliser: packed cell coordinates are far from uniform.
std::uint64_t mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

std::string LoopClosureOptions::validate() const {
  if (!(radius_m > 0.0) || !std::isfinite(radius_m)) return "radius_m must be a finite number > 0";
  if (min_pose_gap < 1) return "min_pose_gap must be >= 1";
  if (!(rearm_distance_m >= radius_m) || !std::isfinite(rearm_distance_m)) {
    return "rearm_distance_m must be a finite number >= radius_m";
  }
  if (!(keyframe_spacing_m > 0.0) || !(keyframe_spacing_m <= 0.5 * radius_m)) {
    return "keyframe_spacing_m must be > 0 and <= radius_m / 2";
  }
  return {};
}

LoopClosureDetector::LoopClosureDetector(const LoopClosureOptions& options)
    : options_(options.validate().empty() ? options : LoopClosureOptions{}),
      inv_cell_(1.0 / options_.radius_m) {
  keys_.reserve(options_.reserve_keyframes);
  std::size_t slots = 64;
  while (slots < 2 * options_.reserve_keyframes) slots *= 2;
  table_.assign(slots, Slot{});
  pending_.reserve(256);
}

void LoopClosureDetector::reset() {
  keys_.clear();
  std::fill(table_.begin(), table_.end(), Slot{});
  used_slots_ = 0;
  pending_.clear();
  poses_ = 0;
  triggers_ = 0;
  armed_ = true;
  left_trigger_ = false;
}

std::int64_t LoopClosureDetector::pack(std::int64_t x, std::int64_t y, std::int64_t z) const {
  // 21 bits an axis: +-2^20 cells of radius_m (+-524 km at 0.5 m); the sign bit stays clear.
  constexpr std::int64_t kMask = (std::int64_t{1} << 21) - 1;
  return ((x & kMask) << 42) | ((y & kMask) << 21) | (z & kMask);
}

std::int64_t LoopClosureDetector::cell_key(const Eigen::Vector3d& p) const {
  return pack(static_cast<std::int64_t>(std::floor(p.x() * inv_cell_)),
              static_cast<std::int64_t>(std::floor(p.y() * inv_cell_)),
              static_cast<std::int64_t>(std::floor(p.z() * inv_cell_)));
}

const LoopClosureDetector::Slot* LoopClosureDetector::find_slot(std::int64_t cell) const {
  const std::size_t mask = table_.size() - 1;
  for (std::size_t i = mix(static_cast<std::uint64_t>(cell)) & mask;; i = (i + 1) & mask) {
    if (table_[i].cell == cell || table_[i].cell == kEmpty) return &table_[i];
  }
}

LoopClosureDetector::Slot* LoopClosureDetector::find_slot(std::int64_t cell) {
  return const_cast<Slot*>(std::as_const(*this).find_slot(cell));
}

void LoopClosureDetector::grow_table() {
  std::vector<Slot> old(table_.size() * 2, Slot{});
  old.swap(table_);
  for (const Slot& s : old) {
    if (s.cell != kEmpty) *find_slot(s.cell) = s;
  }
}

void LoopClosureDetector::insert_key(const Eigen::Vector3d& p) {
  if (2 * (used_slots_ + 1) > table_.size()) grow_table();
  const auto index = static_cast<std::int32_t>(keys_.size());
  Slot* slot = find_slot(cell_key(p));
  if (slot->cell == kEmpty) {
    slot->cell = cell_key(p);
    ++used_slots_;
  }
  keys_.push_back({p, poses_, slot->head, false});
  slot->head = index;
  pending_.push_back(index);
}

std::int32_t LoopClosureDetector::match(const Eigen::Vector3d& p) const {
  if (poses_ < options_.min_pose_gap) return -1;
  const std::uint64_t newest = poses_ - options_.min_pose_gap;  // oldest pose index that counts
  const double r = options_.radius_m;
  const auto lo = [&](double v) {
    return static_cast<std::int64_t>(std::floor((v - r) * inv_cell_));
  };
  const auto hi = [&](double v) {
    return static_cast<std::int64_t>(std::floor((v + r) * inv_cell_));
  };
  std::int32_t best = -1;
  double best_d = r;
  for (std::int64_t z = lo(p.z()); z <= hi(p.z()); ++z) {
    for (std::int64_t y = lo(p.y()); y <= hi(p.y()); ++y) {
      for (std::int64_t x = lo(p.x()); x <= hi(p.x()); ++x) {
        const Slot* slot = find_slot(pack(x, y, z));
        if (slot->cell == kEmpty) continue;
        for (std::int32_t k = slot->head; k >= 0; k = keys_[static_cast<std::size_t>(k)].next) {
          const Key& key = keys_[static_cast<std::size_t>(k)];
          if (key.pose_index > newest || !key.left) continue;
          const double d = box_distance(p, key.position);
          if (d <= best_d) {
            best_d = d;
            best = k;
          }
        }
      }
    }
  }
  return best;
}

std::optional<LoopClosureEvent> LoopClosureDetector::add(const Eigen::Vector3d& p) {
  if (!p.allFinite()) return std::nullopt;  // not a pose: ignored, not counted
  // Keys the robot has now left start to count.
  for (std::size_t i = 0; i < pending_.size();) {
    Key& key = keys_[static_cast<std::size_t>(pending_[i])];
    if (box_distance(p, key.position) > options_.radius_m) {
      key.left = true;
      pending_[i] = pending_.back();
      pending_.pop_back();
    } else {
      ++i;
    }
  }

  std::optional<LoopClosureEvent> event;
  const std::int32_t m = match(p);
  const auto fire = [&](bool lap) {
    const Key& key = keys_[static_cast<std::size_t>(m)];
    event = LoopClosureEvent{poses_, key.pose_index, p, key.position, lap};
    ++triggers_;
    armed_ = false;
    left_trigger_ = false;
    // A lap keeps the place of the return as its anchor, so the laps do not creep backwards.
    if (!lap) trigger_position_ = p;
    trigger_index_ = poses_;
  };
  if (armed_) {
    if (m >= 0) fire(false);
  } else {
    const double from_trigger = box_distance(p, trigger_position_);
    if (from_trigger > options_.rearm_distance_m) left_trigger_ = true;
    if (left_trigger_ && m < 0) {
      armed_ = true;  // the return is over
    } else if (left_trigger_ && m >= 0 && from_trigger <= options_.radius_m &&
               poses_ - trigger_index_ >= options_.min_pose_gap) {
      fire(true);  // the same loop again
    }
  }

  if (keys_.empty() || box_distance(p, keys_.back().position) >= options_.keyframe_spacing_m) {
    insert_key(p);
  }
  ++poses_;
  return event;
}

}  // namespace refmap::pipeline
