#pragma once
// Fast standard normal samples for per-pixel depth noise. coseek::standard_normal costs two
// 64-bit draws, a log, a sqrt and a cos per sample: about 9 ms for a 640x480 frame, twice the
// frame budget. Here each 12-bit field of a 64-bit random word indexes a table of the normal
// quantiles Phi^-1((i + 0.5) / 4096), scaled to unit variance. The result is a discrete normal
// with 4096 equiprobable levels (mean exactly 0, standard deviation exactly 1, tails cut at 3.5
// sigma), library-independent like standard_normal; the table (16 KB) stays in the L1 cache.

#include <cstddef>
#include <vector>

namespace coseek::sim::detail {

// Phi^-1(p) for p in (0, 1), accurate to double precision (rational start + one Halley step).
[[nodiscard]] double normal_quantile(double p);

class QuantileNormal {
 public:
  static constexpr int kBits = 12;
  static constexpr std::size_t kLevels = std::size_t{1} << kBits;

  // The shared immutable table (built once, thread-safe).
  [[nodiscard]] static const QuantileNormal& instance();

  // levels()[i] for i < kLevels: the sample of a uniform kBits-bit index i.
  [[nodiscard]] const float* levels() const { return table_.data(); }

 private:
  QuantileNormal();
  std::vector<float> table_;
};

}  // namespace coseek::sim::detail
