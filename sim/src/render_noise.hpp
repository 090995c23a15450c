#pragma once
// Fast standard normal samples for per-pixel depth noise. geometry::standard_normal costs two
// 64-bit draws, a log, a sqrt and a cos per sample: about 9 ms for a 640x480 frame, twice the
// frame budget. Here one 64-bit draw of the same engine gives five samples: each 12-bit part
// indexes a table of the normal quantiles Phi^-1((i + 0.5) / 4096), scaled to unit variance. The
// result is a discrete normal with 4096 equiprobable levels (mean exactly 0, standard deviation
// exactly 1, tails cut at 3.5 sigma), library-independent like standard_normal; the table (16 KB)
// stays in the L1 cache.

#include <cstdint>
#include <vector>

#include "coseek/geometry/random.hpp"

namespace coseek::sim::detail {

// Phi^-1(p) for p in (0, 1), accurate to double precision (rational start + one Halley step).
[[nodiscard]] double normal_quantile(double p);

class QuantileNormal {
 public:
  static constexpr int kBits = 12;
  static constexpr std::size_t kLevels = std::size_t{1} << kBits;
  static constexpr int kPerDraw = 64 / kBits;

  // The shared immutable table (built once, thread-safe).
  [[nodiscard]] static const QuantileNormal& instance();

  [[nodiscard]] const float* levels() const { return table_.data(); }

 private:
  QuantileNormal();
  std::vector<float> table_;
};

// Draws samples, one 64-bit engine output per kPerDraw samples. Keep it a local variable in hot
// loops so that its state stays in registers.
class NormalStream {
 public:
  NormalStream(const QuantileNormal& table, geometry::Rng& rng)
      : levels_(table.levels()), rng_(&rng) {}
  [[nodiscard]] float next() {
    if (left_ == 0) {
      bits_ = (*rng_)();
      left_ = QuantileNormal::kPerDraw;
    }
    const auto i = static_cast<std::size_t>(bits_ & (QuantileNormal::kLevels - 1));
    bits_ >>= QuantileNormal::kBits;
    --left_;
    return levels_[i];
  }

 private:
  const float* levels_;
  geometry::Rng* rng_;
  std::uint64_t bits_ = 0;
  int left_ = 0;
};

}  // namespace coseek::sim::detail
