#include "coseek/reasoning/from_mapping.hpp"

#include <algorithm>

namespace coseek::reasoning {

FrontierInfo frontier_info(const mapping::Frontier& f) {
  return FrontierInfo{f.id, f.centroid_world, f.length_m, true};
}

namespace {
bool has_id(const std::vector<mapping::Frontier>& fs, int id) {
  return std::any_of(fs.begin(), fs.end(), [&](const mapping::Frontier& f) { return f.id == id; });
}
}  // namespace

std::vector<FrontierInfo> frontier_infos(const std::vector<mapping::Frontier>& current,
                                         const std::vector<FrontierInfo>& previous) {
  std::vector<FrontierInfo> out;
  out.reserve(current.size() + previous.size());
  for (const auto& f : current) out.push_back(frontier_info(f));
  for (const auto& p : previous) {
    if (has_id(current, p.id)) continue;
    FrontierInfo gone = p;
    gone.exists = false;
    out.push_back(gone);
  }
  return out;
}

std::vector<int> vanished_frontier_ids(const std::vector<FrontierInfo>& previous,
                                       const std::vector<mapping::Frontier>& current) {
  std::vector<int> ids;
  for (const auto& p : previous) {
    if (p.exists && !has_id(current, p.id)) ids.push_back(p.id);
  }
  return ids;
}

}  // namespace coseek::reasoning
