#include <gtest/gtest.h>

#include "coseek/core/random.hpp"
#include "coseek/geometry/grid2.hpp"
#include "coseek/geometry/pose.hpp"

namespace coseek::geometry {
namespace {

TEST(Grid2, CellOfAndCenterAreInverse) {
  const Grid2 g = Grid2::covering({-1.0, -2.0}, {3.0, 1.0}, 0.05);
  EXPECT_EQ(g.width, 80);
  EXPECT_EQ(g.height, 60);
  for (int y = 0; y < g.height; y += 7) {
    for (int x = 0; x < g.width; x += 5) {
      const Cell c{x, y};
      EXPECT_EQ(g.cell_of(g.center_of(c)), c);
      EXPECT_EQ(g.cell_at(g.index(c)), c);
    }
  }
  EXPECT_FALSE(g.cell_in_grid({-1.01, 0.0}).has_value());
  EXPECT_TRUE(g.cell_in_grid({-0.99, 0.0}).has_value());
}

TEST(Pose, WrapAngleStaysInHalfOpenInterval) {
  for (double a = -20.0; a <= 20.0; a += 0.37) {
    const double w = wrap_angle(a);
    EXPECT_GT(w, -kPi);
    EXPECT_LE(w, kPi);
    EXPECT_NEAR(std::cos(w), std::cos(a), 1e-12);
    EXPECT_NEAR(std::sin(w), std::sin(a), 1e-12);
  }
  EXPECT_DOUBLE_EQ(wrap_angle(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(-kPi), kPi);
}

TEST(Random, DerivedStreamsDifferAndRepeat) {
  EXPECT_EQ(derive_seed(1, "laser"), derive_seed(1, "laser"));
  EXPECT_NE(derive_seed(1, "laser"), derive_seed(1, "camera"));
  EXPECT_NE(derive_seed(1, "laser"), derive_seed(2, "laser"));
  EXPECT_NE(derive_seed(1, "laser", 0), derive_seed(1, "laser", 1));
  // The normal sampler has mean 0 and variance 1 (10^5 samples: standard error ~0.003).
  Rng rng(derive_seed(7, "normal"));
  double sum = 0, sum2 = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double z = standard_normal(rng);
    sum += z;
    sum2 += z * z;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.015);
  EXPECT_NEAR(sum2 / n, 1.0, 0.02);
}

}  // namespace
}  // namespace coseek::geometry
