// Mapped frontiers as reasoning values, and which ones vanished.

#include "coseek/reasoning/from_mapping.hpp"

#include <gtest/gtest.h>

namespace coseek::reasoning {
namespace {

mapping::Frontier mapped(int id, double x, double y, double length_m) {
  mapping::Frontier f;
  f.id = id;
  f.centroid_world = Eigen::Vector2d(x, y);
  f.length_m = length_m;
  return f;
}

TEST(FromMapping, FrontierInfoCarriesIdCentroidAndLength) {
  const FrontierInfo i = frontier_info(mapped(7, 1.5, -2.0, 0.9));
  EXPECT_EQ(i.id, 7);
  EXPECT_DOUBLE_EQ(i.centre_m.x(), 1.5);
  EXPECT_DOUBLE_EQ(i.centre_m.y(), -2.0);
  EXPECT_DOUBLE_EQ(i.length_m, 0.9);
  EXPECT_TRUE(i.exists);
}

TEST(FromMapping, VanishedFrontiersAreKeptAsNotExisting) {
  const std::vector<FrontierInfo> before = {frontier_info(mapped(1, 0, 0, 1)),
                                            frontier_info(mapped(2, 5, 0, 2)),
                                            frontier_info(mapped(3, 9, 9, 3))};
  const std::vector<mapping::Frontier> now = {mapped(2, 5.5, 0, 1.5), mapped(4, 1, 1, 1)};
  EXPECT_EQ(vanished_frontier_ids(before, now), (std::vector<int>{1, 3}));
  const auto infos = frontier_infos(now, before);
  ASSERT_EQ(infos.size(), 4u);
  EXPECT_EQ(infos[0].id, 2);
  EXPECT_DOUBLE_EQ(infos[0].centre_m.x(), 5.5);  // the current geometry wins
  EXPECT_TRUE(infos[0].exists);
  EXPECT_EQ(infos[1].id, 4);
  EXPECT_EQ(infos[2].id, 1);
  EXPECT_FALSE(infos[2].exists);
  EXPECT_EQ(infos[3].id, 3);
  EXPECT_FALSE(infos[3].exists);
  // A frontier already known to be gone is not reported again.
  EXPECT_EQ(vanished_frontier_ids(infos, now), (std::vector<int>{}));
}

}  // namespace
}  // namespace coseek::reasoning
