// Stages of the scene generator checked on their own: the desks' apportionment over rooms.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "../../sim/src/scene_generator_stages.hpp"

namespace coseek::sim {
namespace {

using detail::desks_per_room;
using Counts = std::vector<std::size_t>;

TEST(DesksPerRoom, HandWorkedShares) {
  // Shares 10/3 each: three floors of 3, the one left over to the first room.
  EXPECT_EQ(desks_per_room({10, 10, 10}, 10), (Counts{4, 3, 3}));
  // Whole shares 4 and 2: nothing left over.
  EXPECT_EQ(desks_per_room({6, 3}, 6), (Counts{4, 2}));
  // Shares 2/101 and 200/101: the larger remainder (0.98) wins over 0.02.
  EXPECT_EQ(desks_per_room({1, 100}, 2), (Counts{0, 2}));
  // Shares 0.5 each: equal remainders go to the lower rooms first.
  EXPECT_EQ(desks_per_room({3, 3, 3, 3}, 2), (Counts{1, 1, 0, 0}));
  // Every slot filled.
  EXPECT_EQ(desks_per_room({2, 5}, 7), (Counts{2, 5}));
  EXPECT_EQ(desks_per_room({7}, 7), (Counts{7}));
  // A room without slots gets no desk.
  EXPECT_EQ(desks_per_room({0, 4, 0}, 3), (Counts{0, 3, 0}));
}

// Against the definition of the largest-remainder rule in exact integer arithmetic: with
// C = sum of capacities, room i's share is wanted * cap_i / C = q_i + r_i / C (q_i, r_i
// integers, 0 <= r_i < C). Every room gets q_i or q_i + 1, wanted in all, and a room that gets
// the extra desk has a remainder at least as large as any room with a remainder that does not.
TEST(DesksPerRoom, MatchesTheLargestRemainderRule) {
  std::mt19937_64 rng(20240611);
  for (int trial = 0; trial < 2000; ++trial) {
    const std::size_t rooms = 1 + rng() % 8;
    Counts capacity(rooms);
    std::uint64_t total = 0;
    for (std::size_t& c : capacity) {
      c = rng() % 25;
      total += c;
    }
    if (total == 0) continue;
    const std::size_t wanted = 1 + rng() % total;
    const Counts got = desks_per_room(capacity, wanted);
    ASSERT_EQ(got.size(), rooms);
    std::size_t sum = 0;
    std::uint64_t min_extra_r = total, max_plain_r = 0;  // over rooms with / without the extra
    for (std::size_t i = 0; i < rooms; ++i) {
      const std::uint64_t q = wanted * capacity[i] / total, r = wanted * capacity[i] % total;
      sum += got[i];
      ASSERT_LE(got[i], capacity[i]) << "trial " << trial << " room " << i;
      ASSERT_TRUE(got[i] == q || (got[i] == q + 1 && r > 0)) << "trial " << trial << " room " << i;
      if (got[i] == q + 1) {
        min_extra_r = std::min(min_extra_r, r);
      } else if (r > 0) {
        max_plain_r = std::max(max_plain_r, r);
      }
    }
    EXPECT_EQ(sum, wanted) << "trial " << trial;
    EXPECT_GE(min_extra_r, max_plain_r) << "trial " << trial;
  }
}

}  // namespace
}  // namespace coseek::sim
