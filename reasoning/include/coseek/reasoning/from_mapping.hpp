#pragma once
// Conversions from the mapping layer's types to the reasoning layer's values.

#include <vector>

#include "coseek/mapping/frontiers.hpp"
#include "coseek/reasoning/places.hpp"

namespace coseek::reasoning {

// Id, centroid (world frame, m) and length of a mapped frontier; it exists.
[[nodiscard]] FrontierInfo frontier_info(const mapping::Frontier& f);

// The current frontiers, followed by the previously known ones that are gone (exists = false, in
// the order of `previous`), so that stored candidates through them can be re-estimated
// (thesis 3.3.1) and predictions restarted (3.3.2).
[[nodiscard]] std::vector<FrontierInfo> frontier_infos(
    const std::vector<mapping::Frontier>& current, const std::vector<FrontierInfo>& previous = {});

// Ids in `previous` (that existed) with no frontier of that id in `current`.
[[nodiscard]] std::vector<int> vanished_frontier_ids(const std::vector<FrontierInfo>& previous,
                                                     const std::vector<mapping::Frontier>& current);

}  // namespace coseek::reasoning
