#pragma once
// A 2D occupancy grid built from laser scans with known poses (the simulator's, or a dataset's
// ground truth; coseek does no SLAM). Log-odds cells with OctoMap's sensor model: a hit adds
// logit(prob_hit), a miss adds logit(prob_miss), the result is clamped to [logit(clamp_min),
// logit(clamp_max)]; a never-updated cell is unknown, an updated one is occupied when its
// probability is >= occupied_prob and free otherwise.
//
// One scan updates each cell at most once, hits taking precedence over misses (as OctoMap's
// computeUpdate): the cell containing a return gets a hit, every other cell a beam passes through
// (exact Amanatides-Woo traversal, the end cell excluded) gets a miss. A beam without a return
// (+inf, or a finite range above range_max) clears free space up to range_max and marks nothing
// occupied; NaN and ranges below range_min are ignored.
//
// Near the sensor most beams cross cells that their neighbours cross too. A beam b between two
// coarser beams l < b < r (a binary hierarchy over the beam index) skips the cells within distance
// D of the sensor, D < 1 / (angle_r - angle_l) cells and below both neighbours' lengths: every
// such cell subtends more than that angle, so l or r passes through its interior before ending.
// The cells updated are exactly those of a traversal of every beam; only the visits drop.
//
// A miss leaves a cell at the lower clamp as it is, and within one scan only a hit (applied
// first) lifts a cell off it. So the grid keeps, per block of 8 x 8 cells, a mask of the cells not
// at the lower clamp and a mask of those updated in the current scan; a block where no cell is in
// the first and not the second (or none in the box of the beam's cells there) has nothing a miss
// would change. A beam's cells are not stepped one by one: with the parameter t of every cell
// boundary computed from its coordinate, step k along x comes before step j along y exactly when
// t_x(k) <= t_y(j), so the beam's cell at any boundary is a count of the other axis's boundaries
// before it: the line's cell, with the exact comparison of the two t only within 1e-6 cells of a
// boundary. The beam goes through the 8-cell columns of its major axis (one count each gives the
// blocks it crosses there); in a block with work, each of its minor lines gives the run of cells
// the beam holds (one count each), and only the cells of those runs with their bit set are listed,
// in beam order. The misses are applied after the traversal, in the same order.
//
// integrate() is also built for AVX2 with BMI (x86-64, no FMA: the same operations, the same grid
// bit for bit) and that build is picked at run time; COSEEK_GRID_KERNELS=baseline keeps the other.

#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "coseek/geometry/grid2.hpp"
#include "coseek/mapping/cell_state.hpp"
#include "coseek/mapping/laser_scan.hpp"
#include "coseek/mapping/map_io.hpp"

namespace coseek::mapping {

struct OccupancyGridOptions {
  double resolution_m = 0.05;
  double prob_hit = 0.7;
  double prob_miss = 0.4;
  double clamp_min = 0.12;
  double clamp_max = 0.97;
  double occupied_prob = 0.5;  // OctoMap's default occupancy threshold
  // Grow the grid when a scan reaches beyond it (by at least grow_margin_m on the growing side).
  bool grow_on_demand = true;
  double grow_margin_m = 5.0;
};

// An inclusive box of cells; empty when min > max.
struct CellBox {
  int min_x = std::numeric_limits<int>::max();
  int min_y = std::numeric_limits<int>::max();
  int max_x = std::numeric_limits<int>::min();
  int max_y = std::numeric_limits<int>::min();

  [[nodiscard]] bool empty() const { return min_x > max_x || min_y > max_y; }
  void add(const geometry::Cell& c) {
    if (c.x < min_x) min_x = c.x;
    if (c.y < min_y) min_y = c.y;
    if (c.x > max_x) max_x = c.x;
    if (c.y > max_y) max_y = c.y;
  }
  void add(const CellBox& b) {
    if (b.empty()) return;
    add(geometry::Cell{b.min_x, b.min_y});
    add(geometry::Cell{b.max_x, b.max_y});
  }
  [[nodiscard]] bool contains(const geometry::Cell& c) const {
    return c.x >= min_x && c.x <= max_x && c.y >= min_y && c.y <= max_y;
  }
  [[nodiscard]] long long cell_count() const {
    return empty() ? 0 : static_cast<long long>(max_x - min_x + 1) * (max_y - min_y + 1);
  }
  friend bool operator==(const CellBox& a, const CellBox& b) {
    return (a.empty() && b.empty()) ||
           (a.min_x == b.min_x && a.min_y == b.min_y && a.max_x == b.max_x && a.max_y == b.max_y);
  }
};

// What one integrate() call did.
struct ScanUpdate {
  CellBox changed;        // cells whose state (unknown / free / occupied) changed
  bool grew = false;      // the grid was enlarged first (cell indices shifted)
  int beams_used = 0;     // returns and no-return beams
  int beams_ignored = 0;  // NaN or below range_min
  // Cells given a hit or a miss (misses on cells at the lower clamp, which change nothing, are
  // skipped and not counted).
  std::size_t cells_updated = 0;
  // Cells of the beams' runs computed in blocks with a cell a miss would still change this scan.
  std::size_t cells_visited = 0;
  // Block crossings with nothing listed (every cell of the beam's box there at the lower clamp or
  // updated already this scan).
  std::size_t blocks_skipped = 0;
};

class OccupancyGrid {
 public:
  // An empty grid that takes its bounds from the first scan (grow_on_demand must be set).
  explicit OccupancyGrid(const OccupancyGridOptions& options = {});
  // A grid over fixed bounds (e.g. a scene's: Grid2::covering(scene min, scene max, res)).
  explicit OccupancyGrid(const geometry::Grid2& grid, const OccupancyGridOptions& options = {});

  OccupancyGrid(const OccupancyGrid&) = default;
  OccupancyGrid& operator=(const OccupancyGrid&) = default;
  OccupancyGrid(OccupancyGrid&&) = default;
  OccupancyGrid& operator=(OccupancyGrid&&) = default;

  // Integrates one scan (the pose is scan.world_T_laser). Beams are clipped to the grid when it
  // cannot grow.
  ScanUpdate integrate(const LaserScan& scan);

  // Enlarges the grid (keeping cell alignment and contents) to cover [min, max] plus margin_m.
  // Returns true when it grew.
  bool grow_to_cover(const Eigen::Vector2d& min, const Eigen::Vector2d& max, double margin_m);

  [[nodiscard]] const geometry::Grid2& grid() const { return grid_; }
  [[nodiscard]] const OccupancyGridOptions& options() const { return options_; }
  [[nodiscard]] CellState state(const geometry::Cell& c) const {
    return static_cast<CellState>(states_[grid_.index(c)]);
  }
  [[nodiscard]] CellState state(std::size_t index) const {
    return static_cast<CellState>(states_[index]);
  }
  // Per cell CellState values as bytes (grid order).
  [[nodiscard]] const std::vector<std::uint8_t>& states() const { return states_; }
  [[nodiscard]] float log_odds(const geometry::Cell& c) const {
    return cells_[grid_.index(c)].log_odds;
  }
  // Occupancy probability; 0.5 for unknown cells.
  [[nodiscard]] double probability(const geometry::Cell& c) const;
  // Indices of the cells whose state changed in the last integrate(), in update order.
  [[nodiscard]] const std::vector<std::uint32_t>& changed_cells() const { return changed_; }
  // Sets a cell's state directly (log-odds at the clamp bound of that state; unknown resets).
  void set_state(const geometry::Cell& c, CellState s);

  // The map as a map_server file (states and probabilities).
  [[nodiscard]] MapFile to_map_file(const MapFileOptions& options = {}) const;

 private:
  ScanUpdate integrate_scan(const LaserScan& scan);  // integrate()'s body, in both builds
  ScanUpdate integrate_avx2(const LaserScan& scan);  // the AVX2 build (x86-64)
  void update_cell(std::uint32_t index, float delta);
  void record_change(std::uint32_t index);
  void ensure_direction_table(const LaserScan& scan);
  void rebuild_blocks();
  [[nodiscard]] bool at_lower_clamp(std::size_t index) const {
    return cells_[index].state != static_cast<std::uint8_t>(CellState::kUnknown) &&
           cells_[index].log_odds <= min_;
  }
  [[nodiscard]] std::size_t block_of(unsigned x, unsigned y) const {
    return static_cast<std::size_t>(y >> kBlockShift) * blocks_w_ + (x >> kBlockShift);
  }

  OccupancyGridOptions options_;
  geometry::Grid2 grid_;
  // What an update changes, in one place.
  struct PackedCell {
    float log_odds = 0.f;
    std::uint8_t state = 0;  // CellState
  };
  std::vector<PackedCell> cells_;
  std::vector<std::uint8_t> states_;  // copy of the states, written on change
  // Per 8 x 8 block (row-major over the blocks), bit (y % 8) * 8 + x % 8 of:
  // live: the cell is inside the grid and not free at the lower clamp (a miss changes it);
  // done: the cell was updated in the current scan (all clear between scans).
  struct BlockMasks {
    std::uint64_t live = 0;
    std::uint64_t done = 0;
  };
  static constexpr int kBlockShift = 3;
  std::vector<BlockMasks> blocks_;
  std::vector<std::uint32_t> touched_blocks_;  // blocks with done bits in the current scan
  // The cells a scan's misses change, in traversal order: cell index, and block * 64 + bit.
  struct MissEntry {
    std::uint32_t index;
    std::uint32_t block_bit;
  };
  std::vector<MissEntry> misses_;
  std::size_t blocks_w_ = 0;
  std::vector<std::uint32_t> changed_;
  CellBox changed_box_;
  float hit_ = 0.f, miss_ = 0.f, min_ = 0.f, max_ = 0.f, occupied_ = 0.f;
  // Beam directions in the sensor frame, cached for the last scan geometry.
  std::vector<double> cos_, sin_;
  double table_angle_min_ = std::numeric_limits<double>::quiet_NaN();
  double table_increment_ = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> end_x_, end_y_;  // beam end points (world)
  std::vector<std::uint8_t> kind_scratch_;
  std::vector<double> length_scratch_;        // beam length in metres (0: ignored)
  std::vector<geometry::Cell> cell_scratch_;  // end cells
  // How a beam is traversed: not at all, with bounds checks, or walked from cell (from_x, from_y)
  // with extents dx, dy (cells) and their inverses (0 along an axis without steps).
  struct BeamPlan {
    std::uint8_t how;
    int from_x, from_y;
    double dx, dy, inv_dx, inv_dy;
  };
  std::vector<BeamPlan> plan_scratch_;
  bool avx2_kernels_ = false;  // integrate() runs the AVX2 build

  // integrate_scan()'s stages, in order (always inlined into it; see occupancy_grid.cpp).
  struct ScanBox;
  struct ScanFrame;
  struct WalkCounts;
  ScanBox compute_beam_ends(const LaserScan& scan, ScanUpdate& result);
  void prefetch_block_masks(const ScanBox& box, const ScanFrame& f);
  std::size_t apply_hits(std::size_t n, const ScanFrame& f);
  void plan_beams(const LaserScan& scan, const ScanFrame& f);
  void traverse_beams(std::size_t n, const ScanFrame& f, WalkCounts& counts);
  void list_clipped_misses(std::size_t i, const geometry::Cell& end, const ScanFrame& f,
                           std::size_t& miss_count, std::size_t& visited);
  void walk_beam(const BeamPlan& p, const geometry::Cell& end, const ScanFrame& f,
                 std::size_t& miss_count, std::size_t& visited, std::size_t& skipped);
  std::size_t apply_misses(std::size_t count);
};

}  // namespace coseek::mapping
