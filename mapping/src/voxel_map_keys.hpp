#pragma once
// Private helpers of the voxel map: packed keys, Morton order and a flat hash set of keys.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <octomap/OcTreeKey.h>

namespace coseek::mapping::detail {

// The three 16-bit key components in one word.
[[nodiscard]] inline std::uint64_t pack(const octomap::OcTreeKey& k) {
  return static_cast<std::uint64_t>(k[0]) | (static_cast<std::uint64_t>(k[1]) << 16) |
         (static_cast<std::uint64_t>(k[2]) << 32);
}
[[nodiscard]] inline octomap::OcTreeKey unpack(std::uint64_t p) {
  return octomap::OcTreeKey(static_cast<octomap::key_type>(p & 0xFFFF),
                            static_cast<octomap::key_type>((p >> 16) & 0xFFFF),
                            static_cast<octomap::key_type>((p >> 32) & 0xFFFF));
}

// Spreads the low 16 bits of x to every third bit.
[[nodiscard]] inline std::uint64_t spread3(std::uint64_t x) {
  x &= 0xFFFFULL;
  x = (x | (x << 32)) & 0x1F00000000FFFFULL;
  x = (x | (x << 16)) & 0x1F0000FF0000FFULL;
  x = (x | (x << 8)) & 0x100F00F00F00F00FULL;
  x = (x | (x << 4)) & 0x10C30C30C30C30C3ULL;
  x = (x | (x << 2)) & 0x1249249249249249ULL;
  return x;
}

// Morton code whose 3-bit group at 3 * (15 - depth) is OcTree's child index at `depth` (root 0):
// sorting by it visits the tree depth-first with children in index order.
[[nodiscard]] inline std::uint64_t morton(const octomap::OcTreeKey& k) {
  return spread3(k[0]) | (spread3(k[1]) << 1) | (spread3(k[2]) << 2);
}

[[nodiscard]] inline std::uint64_t compact3(std::uint64_t x) {
  x &= 0x1249249249249249ULL;
  x = (x ^ (x >> 2)) & 0x10C30C30C30C30C3ULL;
  x = (x ^ (x >> 4)) & 0x100F00F00F00F00FULL;
  x = (x ^ (x >> 8)) & 0x1F0000FF0000FFULL;
  x = (x ^ (x >> 16)) & 0x1F00000000FFFFULL;
  x = (x ^ (x >> 32)) & 0x1FFFFFULL;
  return x;
}
[[nodiscard]] inline octomap::OcTreeKey unmorton(std::uint64_t m) {
  return octomap::OcTreeKey(static_cast<octomap::key_type>(compact3(m)),
                            static_cast<octomap::key_type>(compact3(m >> 1)),
                            static_cast<octomap::key_type>(compact3(m >> 2)));
}

// Open addressing (linear probing) set of packed keys; keeps its memory between frames.
class FlatKeySet {
 public:
  FlatKeySet() { rehash(1u << 12); }

  void clear() {
    if (!keys_.empty()) std::fill(slots_.begin(), slots_.end(), kEmpty);
    keys_.clear();
  }
  // True when `k` was not in the set.
  bool insert(std::uint64_t k) {
    if ((keys_.size() + 1) * 2 > slots_.size()) rehash(slots_.size() * 2);
    std::size_t i = slot_of(k);
    while (true) {
      const std::uint64_t s = slots_[i];
      if (s == k) return false;
      if (s == kEmpty) {
        slots_[i] = k;
        keys_.push_back(k);
        return true;
      }
      i = (i + 1) & mask_;
    }
  }
  [[nodiscard]] bool contains(std::uint64_t k) const {
    std::size_t i = slot_of(k);
    while (true) {
      const std::uint64_t s = slots_[i];
      if (s == k) return true;
      if (s == kEmpty) return false;
      i = (i + 1) & mask_;
    }
  }
  [[nodiscard]] std::size_t size() const { return keys_.size(); }
  // The keys in insertion order.
  [[nodiscard]] const std::vector<std::uint64_t>& keys() const { return keys_; }

 private:
  static constexpr std::uint64_t kEmpty = ~0ULL;  // never a packed key (48 bits)

  [[nodiscard]] std::size_t slot_of(std::uint64_t k) const {
    return static_cast<std::size_t>((k * 0x9E3779B97F4A7C15ULL) >> shift_);
  }
  void rehash(std::size_t capacity) {
    slots_.assign(capacity, kEmpty);
    mask_ = capacity - 1;
    int bits = 0;
    while ((std::size_t{1} << bits) < capacity) ++bits;
    shift_ = 64 - bits;
    for (std::uint64_t k : keys_) {
      std::size_t i = slot_of(k);
      while (slots_[i] != kEmpty) i = (i + 1) & mask_;
      slots_[i] = k;
    }
  }

  std::vector<std::uint64_t> slots_;
  std::vector<std::uint64_t> keys_;
  std::size_t mask_ = 0;
  int shift_ = 64;
};

}  // namespace coseek::mapping::detail
