#pragma once
// Frontiers (thesis 3.1.1): boundaries between known free space and unknown space.
//
// A frontier cell is a free cell with at least one unknown 4-neighbour (a neighbour outside the
// grid counts as unknown when FrontierOptions::grid_edge_is_unknown). Frontier cells are
// clustered 8-connected; a cluster shorter than min_length_m (length = cells x resolution) is no
// frontier.
//
// Ids persist while a frontier does, also while the robot pushes it forward (a pushed frontier
// often shares no cell with its old self). After each update, for every pair (previous frontier
// P, new frontier N): shared = the cells of N that were cells of P; near = the cells of N whose
// centre lies within id_match_radius_m of the centre of a cell of P (P dilated by a disc). Pairs
// with near > 0 are taken by decreasing shared, then decreasing near, then increasing id of P,
// then increasing first cell index of N, and N gets the id of P when neither is taken yet (so each
// previous id is used at most once). Hence an unchanged frontier always keeps its id; when a
// frontier splits, the part sharing the most cells (or, none sharing any, the part with the most
// cells near it) keeps the id; when frontiers merge, the merged one keeps the id of the one it
// shares most cells with (then is nearest to, then the smaller id). The new frontiers left over
// get fresh ids (never used before, increasing from 1) in increasing order of their first cell
// index; an id whose frontier disappeared is never given again. Frontiers are listed in
// increasing order of their first cell index (row-major).
//
// The incremental update looks only at the cells a scan changed, their neighbours and the
// clusters touching them, and gives exactly the result of a full recomputation, ids included.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "coseek/geometry/grid2.hpp"
#include "coseek/mapping/occupancy_grid.hpp"

namespace coseek::mapping {

struct FrontierOptions {
  double min_length_m = 0.3;
  bool grid_edge_is_unknown = true;
  // Radius of the disc by which a previous frontier is dilated when matching ids (metres).
  double id_match_radius_m = 0.5;
};

struct Frontier {
  int id = 0;
  std::vector<geometry::Cell> cells;                         // increasing cell index (row-major)
  Eigen::Vector2d centroid_world = Eigen::Vector2d::Zero();  // mean of the cell centres (m)
  double length_m = 0.0;                                     // cells x resolution
  CellBox bbox;

  // The frontier cell whose centre is nearest to `point_world` (ties: the first in `cells`).
  [[nodiscard]] geometry::Cell nearest_cell(const geometry::Grid2& grid,
                                            const Eigen::Vector2d& point_world) const;
};

// True when cell `index` is a frontier cell of the state layer (CellState bytes, grid order).
[[nodiscard]] bool is_frontier_cell(const geometry::Grid2& grid,
                                    const std::vector<std::uint8_t>& states, std::size_t index,
                                    bool grid_edge_is_unknown = true);

class FrontierMap {
 public:
  explicit FrontierMap(const FrontierOptions& options = {});

  // Full recomputation from every cell; ids follow the rule above against the current frontiers.
  void recompute(const OccupancyGrid& grid);
  void recompute(const geometry::Grid2& grid, const std::vector<std::uint8_t>& states);

  // Incremental update after OccupancyGrid::integrate() (uses grid.changed_cells(); a grown grid
  // is handled). The first call on an empty FrontierMap does a full recomputation.
  void update(const OccupancyGrid& grid);
  // The cells whose state may have changed since the last update, by index or as a box.
  void update(const geometry::Grid2& grid, const std::vector<std::uint8_t>& states,
              const std::vector<std::uint32_t>& changed_cells);
  void update(const geometry::Grid2& grid, const std::vector<std::uint8_t>& states,
              const CellBox& changed);

  [[nodiscard]] const std::vector<Frontier>& frontiers() const { return frontiers_; }
  [[nodiscard]] const Frontier* find(int id) const;
  // The id of the frontier holding the cell, 0 when none.
  [[nodiscard]] int frontier_id_at(const geometry::Cell& c) const;
  [[nodiscard]] const geometry::Grid2& grid() const { return grid_; }
  [[nodiscard]] const FrontierOptions& options() const { return options_; }
  // Cells examined by the last update (for benchmarks and tests of locality).
  [[nodiscard]] std::size_t last_cells_examined() const { return examined_; }

 private:
  struct Component {
    std::vector<std::uint32_t> cells;  // sorted
    int id = 0;                        // 0: shorter than min_length_m
    bool alive = false;
  };
  void remap_to(const geometry::Grid2& grid);
  void dissolve(int slot, std::vector<std::uint32_t>& seeds);
  void flood_and_assign(std::vector<std::uint32_t>& seeds, std::vector<int>& dissolved_ids);
  [[nodiscard]] Frontier make_frontier(const Component& comp) const;
  // Counts the cells of each new frontier near `prev` (within id_match_radius_m of one of its
  // cells) into near[k] (0 when none).
  void count_near(const Frontier& prev, const std::vector<Frontier>& fresh,
                  std::vector<std::size_t>& near);

  FrontierOptions options_;
  geometry::Grid2 grid_;
  bool initialised_ = false;
  std::vector<std::uint8_t> is_frontier_;
  std::vector<std::int32_t> comp_;     // component slot per cell, -1 when none
  std::vector<std::int32_t> prev_id_;  // scratch: previous frontier id per cell during an update
  std::vector<Component> comps_;
  std::vector<int> free_slots_;
  std::vector<std::uint8_t> dissolve_mark_;  // per slot
  std::vector<Frontier> frontiers_;
  int next_id_ = 1;
  std::size_t examined_ = 0;
  std::vector<std::uint32_t> stack_;
  std::vector<std::uint8_t> dilated_;  // scratch bitmap over a dilated frontier's box
};

}  // namespace coseek::mapping
