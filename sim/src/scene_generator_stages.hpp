#pragma once
// Stages of the scene generator (scene_generator.cpp) that are checked on their own. Not
// installed.

#include <cstddef>
#include <vector>

namespace coseek::sim::detail {

// Spreads `wanted` desks over rooms holding room_capacity[i] desk slots each, in proportion to
// capacity by the largest-remainder rule: each room gets the floor of its share
// wanted * room_capacity[i] / sum(room_capacity), then the rooms with the largest fractional
// parts (ties to the lower index) one more each until `wanted` are given; no room gets more
// than its capacity. Precondition: sum(room_capacity) >= wanted, and > 0.
[[nodiscard]] std::vector<std::size_t> desks_per_room(const std::vector<std::size_t>& room_capacity,
                                                      std::size_t wanted);

}  // namespace coseek::sim::detail
