#include "coseek/mapping/frontiers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include "coseek/core/error.hpp"

namespace coseek::mapping {
namespace {

constexpr std::uint8_t kFree = static_cast<std::uint8_t>(CellState::kFree);
constexpr std::uint8_t kUnknown = static_cast<std::uint8_t>(CellState::kUnknown);

}  // namespace

geometry::Cell Frontier::nearest_cell(const geometry::Grid2& grid,
                                      const Eigen::Vector2d& point_world) const {
  geometry::Cell best{};
  double best_d2 = std::numeric_limits<double>::infinity();
  for (const geometry::Cell& c : cells) {
    const double d2 = (grid.center_of(c) - point_world).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = c;
    }
  }
  return best;
}

bool is_frontier_cell(const geometry::Grid2& grid, const std::vector<std::uint8_t>& states,
                      std::size_t index, bool grid_edge_is_unknown) {
  if (states[index] != kFree) return false;
  const int w = grid.width, h = grid.height;
  const int x = static_cast<int>(index % static_cast<std::size_t>(w));
  const int y = static_cast<int>(index / static_cast<std::size_t>(w));
  if (x > 0 ? states[index - 1] == kUnknown : grid_edge_is_unknown) return true;
  if (x + 1 < w ? states[index + 1] == kUnknown : grid_edge_is_unknown) return true;
  if (y > 0 ? states[index - w] == kUnknown : grid_edge_is_unknown) return true;
  if (y + 1 < h ? states[index + w] == kUnknown : grid_edge_is_unknown) return true;
  return false;
}

FrontierMap::FrontierMap(const FrontierOptions& options) : options_(options) {
  if (!(options.id_match_radius_m >= 0.0) || !std::isfinite(options.id_match_radius_m)) {
    throw Error("frontiers: id_match_radius_m must be a finite non-negative distance");
  }
}

const Frontier* FrontierMap::find(int id) const {
  for (const Frontier& f : frontiers_) {
    if (f.id == id) return &f;
  }
  return nullptr;
}

int FrontierMap::frontier_id_at(const geometry::Cell& c) const {
  if (!initialised_ || !grid_.contains(c)) return 0;
  const std::int32_t slot = comp_[grid_.index(c)];
  return slot < 0 ? 0 : comps_[static_cast<std::size_t>(slot)].id;
}

void FrontierMap::recompute(const OccupancyGrid& grid) { recompute(grid.grid(), grid.states()); }

void FrontierMap::recompute(const geometry::Grid2& grid, const std::vector<std::uint8_t>& states) {
  if (states.size() != grid.size()) throw Error("frontiers: state layer does not match the grid");
  if (initialised_ && !(grid == grid_)) remap_to(grid);
  if (!initialised_) {
    grid_ = grid;
    is_frontier_.assign(grid.size(), 0);
    comp_.assign(grid.size(), -1);
    prev_id_.assign(grid.size(), 0);
    initialised_ = true;
  }
  std::vector<std::uint32_t> seeds;
  std::vector<int> dissolved_ids;
  for (std::size_t slot = 0; slot < comps_.size(); ++slot) {
    if (!comps_[slot].alive) continue;
    const int id = comps_[slot].id;
    if (id > 0) dissolved_ids.push_back(id);
    std::vector<std::uint32_t> unused;
    dissolve(static_cast<int>(slot), unused);
  }
  for (std::size_t i = 0; i < grid_.size(); ++i) {
    is_frontier_[i] = is_frontier_cell(grid_, states, i, options_.grid_edge_is_unknown) ? 1 : 0;
    if (is_frontier_[i]) seeds.push_back(static_cast<std::uint32_t>(i));
  }
  examined_ = grid_.size();
  flood_and_assign(seeds, dissolved_ids);
}

void FrontierMap::update(const OccupancyGrid& grid) {
  update(grid.grid(), grid.states(), grid.changed_cells());
}

void FrontierMap::update(const geometry::Grid2& grid, const std::vector<std::uint8_t>& states,
                         const CellBox& changed) {
  std::vector<std::uint32_t> cells;
  if (!changed.empty()) {
    for (int y = std::max(0, changed.min_y); y <= std::min(grid.height - 1, changed.max_y); ++y) {
      for (int x = std::max(0, changed.min_x); x <= std::min(grid.width - 1, changed.max_x); ++x) {
        cells.push_back(static_cast<std::uint32_t>(grid.index({x, y})));
      }
    }
  }
  update(grid, states, cells);
}

void FrontierMap::update(const geometry::Grid2& grid, const std::vector<std::uint8_t>& states,
                         const std::vector<std::uint32_t>& changed_cells) {
  if (states.size() != grid.size()) throw Error("frontiers: state layer does not match the grid");
  if (!initialised_) {
    recompute(grid, states);
    return;
  }
  std::vector<std::uint32_t> extra;
  if (!(grid == grid_)) {
    const geometry::Grid2 old = grid_;
    remap_to(grid);
    if (!initialised_) {  // the new grid does not contain the old one
      recompute(grid, states);
      return;
    }
    if (!options_.grid_edge_is_unknown) {
      // The old border cells now have real neighbours: re-examine them.
      const int ox =
          static_cast<int>(std::lround((old.origin_x - grid.origin_x) / grid.resolution));
      const int oy =
          static_cast<int>(std::lround((old.origin_y - grid.origin_y) / grid.resolution));
      for (int y = 0; y < old.height; ++y) {
        for (int x = 0; x < old.width; ++x) {
          if (x != 0 && y != 0 && x != old.width - 1 && y != old.height - 1) continue;
          extra.push_back(static_cast<std::uint32_t>(grid.index({x + ox, y + oy})));
        }
      }
    }
  }
  const int w = grid_.width, h = grid_.height;
  std::vector<std::uint32_t> candidates;
  candidates.reserve((changed_cells.size() + extra.size()) * 5);
  auto add_candidate = [&](std::uint32_t i) {
    candidates.push_back(i);
    is_frontier_[i] = is_frontier_cell(grid_, states, i, options_.grid_edge_is_unknown) ? 1 : 0;
  };
  for (const std::vector<std::uint32_t>* list :
       {&changed_cells, static_cast<const std::vector<std::uint32_t>*>(&extra)}) {
    for (const std::uint32_t i : *list) {
      const int x = static_cast<int>(i % static_cast<unsigned>(w));
      const int y = static_cast<int>(i / static_cast<unsigned>(w));
      add_candidate(i);
      if (x > 0) add_candidate(i - 1);
      if (x + 1 < w) add_candidate(i + 1);
      if (y > 0) add_candidate(i - static_cast<unsigned>(w));
      if (y + 1 < h) add_candidate(i + static_cast<unsigned>(w));
    }
  }
  examined_ = candidates.size();
  // Clusters holding a candidate, or 8-adjacent to a candidate that is now a frontier cell.
  dissolve_mark_.assign(comps_.size(), 0);
  std::vector<int> marked;
  auto mark = [&](std::int32_t slot) {
    if (slot >= 0 && !dissolve_mark_[static_cast<std::size_t>(slot)]) {
      dissolve_mark_[static_cast<std::size_t>(slot)] = 1;
      marked.push_back(slot);
    }
  };
  for (const std::uint32_t i : candidates) {
    mark(comp_[i]);
    if (!is_frontier_[i]) continue;
    const int x = static_cast<int>(i % static_cast<unsigned>(w));
    const int y = static_cast<int>(i / static_cast<unsigned>(w));
    for (int ny = std::max(0, y - 1); ny <= std::min(h - 1, y + 1); ++ny) {
      for (int nx = std::max(0, x - 1); nx <= std::min(w - 1, x + 1); ++nx) {
        mark(comp_[static_cast<std::size_t>(ny) * w + nx]);
      }
    }
  }
  std::vector<std::uint32_t> seeds;
  std::vector<int> dissolved_ids;
  for (const int slot : marked) {
    if (comps_[static_cast<std::size_t>(slot)].id > 0) {
      dissolved_ids.push_back(comps_[static_cast<std::size_t>(slot)].id);
    }
    dissolve(slot, seeds);
  }
  for (const std::uint32_t i : candidates) {
    if (is_frontier_[i] && comp_[i] < 0) seeds.push_back(i);
  }
  flood_and_assign(seeds, dissolved_ids);
}

void FrontierMap::dissolve(int slot, std::vector<std::uint32_t>& seeds) {
  Component& c = comps_[static_cast<std::size_t>(slot)];
  for (const std::uint32_t i : c.cells) {
    comp_[i] = -1;
    if (c.id > 0) prev_id_[i] = c.id;
    if (is_frontier_[i]) seeds.push_back(i);
  }
  c.alive = false;
  free_slots_.push_back(slot);
}

Frontier FrontierMap::make_frontier(const Component& comp) const {
  Frontier f;
  f.id = comp.id;
  f.cells.reserve(comp.cells.size());
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (const std::uint32_t i : comp.cells) {
    const geometry::Cell c = grid_.cell_at(i);
    f.cells.push_back(c);
    f.bbox.add(c);
    sum += grid_.center_of(c);
  }
  f.centroid_world = sum / static_cast<double>(comp.cells.size());
  f.length_m = static_cast<double>(comp.cells.size()) * grid_.resolution;
  return f;
}

void FrontierMap::flood_and_assign(std::vector<std::uint32_t>& seeds,
                                   std::vector<int>& dissolved_ids) {
  const int w = grid_.width, h = grid_.height;
  std::vector<int> kept;  // slots of new clusters long enough to be frontiers
  for (const std::uint32_t s : seeds) {
    if (!is_frontier_[s] || comp_[s] >= 0) continue;
    int slot;
    if (!free_slots_.empty()) {
      slot = free_slots_.back();
      free_slots_.pop_back();
    } else {
      slot = static_cast<int>(comps_.size());
      comps_.emplace_back();
    }
    Component& comp = comps_[static_cast<std::size_t>(slot)];
    comp.cells.clear();
    comp.id = 0;
    comp.alive = true;
    stack_.clear();
    stack_.push_back(s);
    comp_[s] = slot;
    while (!stack_.empty()) {
      const std::uint32_t i = stack_.back();
      stack_.pop_back();
      comp.cells.push_back(i);
      const int x = static_cast<int>(i % static_cast<unsigned>(w));
      const int y = static_cast<int>(i / static_cast<unsigned>(w));
      for (int ny = std::max(0, y - 1); ny <= std::min(h - 1, y + 1); ++ny) {
        for (int nx = std::max(0, x - 1); nx <= std::min(w - 1, x + 1); ++nx) {
          const std::size_t n = static_cast<std::size_t>(ny) * w + nx;
          if (is_frontier_[n] && comp_[n] < 0) {
            comp_[n] = slot;
            stack_.push_back(static_cast<std::uint32_t>(n));
          }
        }
      }
    }
    std::sort(comp.cells.begin(), comp.cells.end());
    if (static_cast<double>(comp.cells.size()) * grid_.resolution + 1e-9 >= options_.min_length_m) {
      kept.push_back(slot);
    }
  }
  auto first_cell = [&](int slot) { return comps_[static_cast<std::size_t>(slot)].cells.front(); };
  std::sort(kept.begin(), kept.end(), [&](int a, int b) { return first_cell(a) < first_cell(b); });
  std::vector<Frontier> fresh;
  fresh.reserve(kept.size());
  for (const int slot : kept)
    fresh.push_back(make_frontier(comps_[static_cast<std::size_t>(slot)]));

  // Shared cells with the dissolved frontiers, per new frontier: (previous id, count), by id.
  std::vector<std::vector<std::pair<int, std::size_t>>> shared(kept.size());
  std::vector<int> ids;
  for (std::size_t k = 0; k < kept.size(); ++k) {
    ids.clear();
    for (const std::uint32_t i : comps_[static_cast<std::size_t>(kept[k])].cells) {
      if (prev_id_[i] > 0) ids.push_back(prev_id_[i]);
    }
    std::sort(ids.begin(), ids.end());
    for (std::size_t a = 0; a < ids.size();) {
      std::size_t b = a;
      while (b < ids.size() && ids[b] == ids[a]) ++b;
      shared[k].emplace_back(ids[a], b - a);
      a = b;
    }
  }
  std::sort(dissolved_ids.begin(), dissolved_ids.end());
  auto dissolved = [&](int id) {
    return std::binary_search(dissolved_ids.begin(), dissolved_ids.end(), id);
  };
  // Candidate pairs: (shared, near, previous id, order of the new one), near > 0.
  std::vector<std::tuple<std::size_t, std::size_t, int, std::size_t>> pairs;
  std::vector<std::size_t> near;
  for (const Frontier& prev : frontiers_) {
    if (!dissolved(prev.id)) continue;
    count_near(prev, fresh, near);
    for (std::size_t k = 0; k < fresh.size(); ++k) {
      if (near[k] == 0) continue;
      const auto& sk = shared[k];
      const auto it =
          std::lower_bound(sk.begin(), sk.end(), std::make_pair(prev.id, std::size_t{0}));
      const std::size_t common = it != sk.end() && it->first == prev.id ? it->second : 0;
      pairs.emplace_back(common, near[k], prev.id, k);
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const auto& p, const auto& q) {
    if (std::get<0>(p) != std::get<0>(q)) return std::get<0>(p) > std::get<0>(q);
    if (std::get<1>(p) != std::get<1>(q)) return std::get<1>(p) > std::get<1>(q);
    if (std::get<2>(p) != std::get<2>(q)) return std::get<2>(p) < std::get<2>(q);
    return std::get<3>(p) < std::get<3>(q);
  });
  std::vector<std::uint8_t> id_used(dissolved_ids.size(), 0);
  for (const auto& [common, close, id, k] : pairs) {
    Component& comp = comps_[static_cast<std::size_t>(kept[k])];
    if (comp.id != 0) continue;
    const auto it = std::lower_bound(dissolved_ids.begin(), dissolved_ids.end(), id);
    std::uint8_t& used = id_used[static_cast<std::size_t>(it - dissolved_ids.begin())];
    if (used) continue;
    used = 1;
    comp.id = id;
  }
  for (std::size_t k = 0; k < kept.size(); ++k) {
    Component& comp = comps_[static_cast<std::size_t>(kept[k])];
    if (comp.id == 0) comp.id = next_id_++;
    fresh[k].id = comp.id;
  }
  // Clear the scratch layer of previous ids.
  for (Frontier& f : frontiers_) {
    if (!dissolved(f.id)) continue;
    for (const geometry::Cell& c : f.cells) prev_id_[grid_.index(c)] = 0;
  }
  frontiers_.erase(std::remove_if(frontiers_.begin(), frontiers_.end(),
                                  [&](const Frontier& f) { return dissolved(f.id); }),
                   frontiers_.end());
  for (Frontier& f : fresh) frontiers_.push_back(std::move(f));
  std::sort(frontiers_.begin(), frontiers_.end(), [&](const Frontier& a, const Frontier& b) {
    return grid_.index(a.cells.front()) < grid_.index(b.cells.front());
  });
}

void FrontierMap::count_near(const Frontier& prev, const std::vector<Frontier>& fresh,
                             std::vector<std::size_t>& near) {
  near.assign(fresh.size(), 0);
  // Disc of radius r cells: offsets (dx, dy) with dx^2 + dy^2 <= r2.
  const double q = options_.id_match_radius_m / grid_.resolution;
  const long r2 = static_cast<long>(std::floor(q * q + 1e-6));
  int r = 0;
  while (static_cast<long>(r + 1) * (r + 1) <= r2) ++r;
  const int x0 = prev.bbox.min_x - r, y0 = prev.bbox.min_y - r;
  const int x1 = prev.bbox.max_x + r, y1 = prev.bbox.max_y + r;
  const int bw = x1 - x0 + 1, bh = y1 - y0 + 1;
  bool any = false;
  for (const Frontier& f : fresh) {
    any =
        any || !(f.bbox.max_x < x0 || f.bbox.min_x > x1 || f.bbox.max_y < y0 || f.bbox.min_y > y1);
  }
  if (!any) return;
  dilated_.assign(static_cast<std::size_t>(bw) * static_cast<std::size_t>(bh), 0);
  std::vector<int> half(static_cast<std::size_t>(2 * r + 1));
  for (int dy = -r; dy <= r; ++dy) {
    int hw = 0;
    while (static_cast<long>(hw + 1) * (hw + 1) + static_cast<long>(dy) * dy <= r2) ++hw;
    half[static_cast<std::size_t>(dy + r)] = hw;
  }
  for (const geometry::Cell& c : prev.cells) {
    for (int dy = -r; dy <= r; ++dy) {
      const int hw = half[static_cast<std::size_t>(dy + r)];
      std::uint8_t* row = dilated_.data() + static_cast<std::size_t>(c.y + dy - y0) * bw;
      std::fill(row + (c.x - hw - x0), row + (c.x + hw - x0) + 1, std::uint8_t{1});
    }
  }
  for (std::size_t k = 0; k < fresh.size(); ++k) {
    const Frontier& f = fresh[k];
    if (f.bbox.max_x < x0 || f.bbox.min_x > x1 || f.bbox.max_y < y0 || f.bbox.min_y > y1) continue;
    std::size_t n = 0;
    for (const geometry::Cell& c : f.cells) {
      if (c.x < x0 || c.x > x1 || c.y < y0 || c.y > y1) continue;
      n += dilated_[static_cast<std::size_t>(c.y - y0) * bw + (c.x - x0)];
    }
    near[k] = n;
  }
}

void FrontierMap::remap_to(const geometry::Grid2& grid) {
  const geometry::Grid2 old = grid_;
  const double fx = (old.origin_x - grid.origin_x) / grid.resolution;
  const double fy = (old.origin_y - grid.origin_y) / grid.resolution;
  const int ox = static_cast<int>(std::lround(fx)), oy = static_cast<int>(std::lround(fy));
  const bool aligned = grid.resolution == old.resolution && std::abs(fx - ox) < 1e-6 &&
                       std::abs(fy - oy) < 1e-6 && ox >= 0 && oy >= 0 &&
                       ox + old.width <= grid.width && oy + old.height <= grid.height;
  if (!aligned) {
    // Start afresh: ids cannot be carried over a grid that does not contain the old one.
    initialised_ = false;
    comps_.clear();
    free_slots_.clear();
    frontiers_.clear();
    return;
  }
  auto to_new = [&](std::uint32_t i) {
    const int x = static_cast<int>(i % static_cast<unsigned>(old.width));
    const int y = static_cast<int>(i / static_cast<unsigned>(old.width));
    return static_cast<std::uint32_t>(static_cast<std::size_t>(y + oy) * grid.width + x + ox);
  };
  std::vector<std::uint8_t> f(grid.size(), 0);
  std::vector<std::int32_t> c(grid.size(), -1);
  for (std::size_t i = 0; i < old.size(); ++i) {
    const std::uint32_t j = to_new(static_cast<std::uint32_t>(i));
    f[j] = is_frontier_[i];
    c[j] = comp_[i];
  }
  is_frontier_.swap(f);
  comp_.swap(c);
  prev_id_.assign(grid.size(), 0);
  for (Component& comp : comps_) {
    for (std::uint32_t& i : comp.cells) i = to_new(i);
  }
  for (Frontier& fr : frontiers_) {
    for (geometry::Cell& cell : fr.cells) {
      cell.x += ox;
      cell.y += oy;
    }
    fr.bbox.min_x += ox;
    fr.bbox.max_x += ox;
    fr.bbox.min_y += oy;
    fr.bbox.max_y += oy;
  }
  grid_ = grid;
  // Centroids from the new grid's cell centres, as a recomputation would give them.
  for (Frontier& fr : frontiers_) {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (const geometry::Cell& cell : fr.cells) sum += grid_.center_of(cell);
    fr.centroid_world = sum / static_cast<double>(fr.cells.size());
  }
}

}  // namespace coseek::mapping
