#pragma once
// Fast standard normal samples for per-pixel depth noise. geometry::standard_normal costs two
// 64-bit draws, a log, a sqrt and a cos per sample: about 9 ms for a 640x480 frame, twice the
// frame budget. Here one 64-bit draw of the same engine gives four samples: each 16-bit part
// indexes a table of the normal quantiles Phi^-1((i + 0.5) / 65536). The result is a discrete
// normal with 65536 equiprobable levels (mean exactly 0, standard deviation 1 - 2e-5, tails cut
// at 4.3 sigma), library-independent like standard_normal.

#include <array>
#include <cstdint>
#include <vector>

#include "coseek/geometry/random.hpp"

namespace coseek::sim::detail {

// Phi^-1(p) for p in (0, 1), accurate to double precision (rational start + one Halley step).
[[nodiscard]] double normal_quantile(double p);

class QuantileNormal {
 public:
  static constexpr int kBits = 16;
  static constexpr std::size_t kLevels = std::size_t{1} << kBits;

  // The shared immutable table (built once, thread-safe).
  [[nodiscard]] static const QuantileNormal& instance();

  [[nodiscard]] float level(std::size_t i) const { return table_[i]; }

  // Draws samples one 64-bit engine output at a time (four samples per output).
  class Stream {
   public:
    Stream(const QuantileNormal& table, geometry::Rng& rng) : table_(table), rng_(rng) {}
    [[nodiscard]] float next() {
      if (left_ == 0) {
        bits_ = rng_();
        left_ = 4;
      }
      const auto i = static_cast<std::size_t>(bits_ & (kLevels - 1));
      bits_ >>= kBits;
      --left_;
      return table_.level(i);
    }

   private:
    const QuantileNormal& table_;
    geometry::Rng& rng_;
    std::uint64_t bits_ = 0;
    int left_ = 0;
  };

 private:
  QuantileNormal();
  std::vector<float> table_;
};

}  // namespace coseek::sim::detail
