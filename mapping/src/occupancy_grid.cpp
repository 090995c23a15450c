#include "coseek/mapping/occupancy_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "coseek/geometry/error.hpp"
#include "coseek/mapping/ray_traversal.hpp"

namespace coseek::mapping {
namespace {

float logit(double p) { return static_cast<float>(std::log(p / (1.0 - p))); }

constexpr std::uint8_t kBeamIgnored = 0, kBeamHit = 1, kBeamClear = 2;
constexpr std::uint8_t kUnknownByte = static_cast<std::uint8_t>(CellState::kUnknown);
constexpr std::uint8_t kFreeByte = static_cast<std::uint8_t>(CellState::kFree);
constexpr std::uint8_t kOccupiedByte = static_cast<std::uint8_t>(CellState::kOccupied);
constexpr int kBlockMask = 7;                                // 8 x 8 cells per block
constexpr std::uint64_t kRowRepeat = 0x0101010101010101ull;  // one bit per row of a block

// Bit of cell (x, y) in its block's masks.
inline std::uint64_t bit_of(unsigned x, unsigned y) {
  return std::uint64_t{1} << (((y & kBlockMask) << 3) | (x & kBlockMask));
}

}  // namespace

OccupancyGrid::OccupancyGrid(const OccupancyGridOptions& options) : options_(options) {
  if (!(options.resolution_m > 0.0)) throw Error("occupancy grid: resolution must be positive");
  grid_.resolution = options.resolution_m;
  grid_.width = 0;
  grid_.height = 0;
  hit_ = logit(options.prob_hit);
  miss_ = logit(options.prob_miss);
  min_ = logit(options.clamp_min);
  max_ = logit(options.clamp_max);
  occupied_ = logit(options.occupied_prob);
}

OccupancyGrid::OccupancyGrid(const geometry::Grid2& grid, const OccupancyGridOptions& options)
    : OccupancyGrid(options) {
  grid_ = grid;
  options_.resolution_m = grid.resolution;
  cells_.assign(grid_.size(), PackedCell{});
  states_.assign(grid_.size(), static_cast<std::uint8_t>(CellState::kUnknown));
  rebuild_blocks();
}

void OccupancyGrid::rebuild_blocks() {
  const unsigned w = static_cast<unsigned>(grid_.width), h = static_cast<unsigned>(grid_.height);
  blocks_w_ = (w + (1u << kBlockShift) - 1) >> kBlockShift;
  const std::size_t blocks_h = (h + (1u << kBlockShift) - 1) >> kBlockShift;
  blocks_.assign(blocks_w_ * blocks_h, BlockMasks{});
  touched_blocks_.clear();
  for (unsigned y = 0; y < h; ++y) {
    const std::size_t row = static_cast<std::size_t>(y) * w;
    for (unsigned x = 0; x < w; ++x) {
      if (!at_lower_clamp(row + x)) blocks_[block_of(x, y)].live |= bit_of(x, y);
    }
  }
}

double OccupancyGrid::probability(const geometry::Cell& c) const {
  const std::size_t i = grid_.index(c);
  if (states_[i] == static_cast<std::uint8_t>(CellState::kUnknown)) return 0.5;
  return 1.0 / (1.0 + std::exp(-static_cast<double>(cells_[i].log_odds)));
}

void OccupancyGrid::set_state(const geometry::Cell& c, CellState s) {
  const std::size_t i = grid_.index(c);
  states_[i] = static_cast<std::uint8_t>(s);
  cells_[i].state = states_[i];
  cells_[i].log_odds = s == CellState::kOccupied ? max_ : (s == CellState::kFree ? min_ : 0.f);
  const unsigned x = static_cast<unsigned>(c.x), y = static_cast<unsigned>(c.y);
  std::uint64_t& live = blocks_[block_of(x, y)].live;
  live = s == CellState::kFree ? live & ~bit_of(x, y) : live | bit_of(x, y);
}

bool OccupancyGrid::grow_to_cover(const Eigen::Vector2d& min, const Eigen::Vector2d& max,
                                  double margin_m) {
  const double res = grid_.resolution;
  if (grid_.width == 0 || grid_.height == 0) {
    grid_ = geometry::Grid2::covering(min - Eigen::Vector2d::Constant(margin_m),
                                      max + Eigen::Vector2d::Constant(margin_m), res);
    cells_.assign(grid_.size(), PackedCell{});
    states_.assign(grid_.size(), static_cast<std::uint8_t>(CellState::kUnknown));
    rebuild_blocks();
    return true;
  }
  const Eigen::Vector2d lo = grid_.min_corner(), hi = grid_.max_corner();
  // Whole cells added on each side (0 when already covered).
  auto cells_below = [&](double want, double have) {
    return want >= have ? 0 : static_cast<int>(std::ceil((have - want + margin_m) / res));
  };
  auto cells_above = [&](double want, double have) {
    return want < have ? 0 : static_cast<int>(std::ceil((want - have + margin_m) / res)) + 1;
  };
  const int add_left = cells_below(min.x(), lo.x()), add_bottom = cells_below(min.y(), lo.y());
  const int add_right = cells_above(max.x(), hi.x()), add_top = cells_above(max.y(), hi.y());
  if (add_left == 0 && add_bottom == 0 && add_right == 0 && add_top == 0) return false;
  geometry::Grid2 g = grid_;
  g.origin_x -= add_left * res;
  g.origin_y -= add_bottom * res;
  g.width += add_left + add_right;
  g.height += add_bottom + add_top;
  std::vector<PackedCell> cells(g.size());
  std::vector<std::uint8_t> st(g.size(), static_cast<std::uint8_t>(CellState::kUnknown));
  for (int y = 0; y < grid_.height; ++y) {
    const std::size_t src = static_cast<std::size_t>(y) * grid_.width;
    const std::size_t dst = static_cast<std::size_t>(y + add_bottom) * g.width + add_left;
    std::copy_n(cells_.begin() + src, grid_.width, cells.begin() + dst);
    std::copy_n(states_.begin() + src, grid_.width, st.begin() + dst);
  }
  grid_ = g;
  cells_.swap(cells);
  states_.swap(st);
  rebuild_blocks();
  return true;
}

void OccupancyGrid::ensure_direction_table(const LaserScan& scan) {
  if (cos_.size() == scan.ranges_m.size() && table_angle_min_ == scan.angle_min_rad &&
      table_increment_ == scan.angle_increment_rad) {
    return;
  }
  const std::size_t n = scan.ranges_m.size();
  cos_.resize(n);
  sin_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    cos_[i] = std::cos(scan.bearing(i));
    sin_[i] = std::sin(scan.bearing(i));
  }
  table_angle_min_ = scan.angle_min_rad;
  table_increment_ = scan.angle_increment_rad;
}

inline void OccupancyGrid::update_cell(std::uint32_t index, float delta) {
  PackedCell& c = cells_[index];
  const std::uint8_t old = c.state;
  float l = c.log_odds + delta;  // 0 while unknown
  l = std::min(std::max(l, min_), max_);
  c.log_odds = l;
  const std::uint8_t now = l >= occupied_ ? kOccupiedByte : kFreeByte;
  c.state = now;
  if (now != old) record_change(index);
}

void OccupancyGrid::record_change(std::uint32_t index) {
  states_[index] = cells_[index].state;
  changed_.push_back(index);
  const unsigned w = static_cast<unsigned>(grid_.width);
  changed_box_.add(geometry::Cell{static_cast<int>(index % w), static_cast<int>(index / w)});
}

ScanUpdate OccupancyGrid::integrate(const LaserScan& scan) {
  ScanUpdate result;
  changed_.clear();
  changed_box_ = CellBox{};
  ensure_direction_table(scan);
  const std::size_t n = scan.ranges_m.size();
  const geometry::Pose2& pose = scan.world_T_laser;
  const Eigen::Vector2d origin = pose.position();
  const double cy = std::cos(pose.yaw), sy = std::sin(pose.yaw);
  end_scratch_.resize(n);
  kind_scratch_.resize(n);
  length_scratch_.resize(n);
  Eigen::Vector2d lo = origin, hi = origin;
  for (std::size_t i = 0; i < n; ++i) {
    const float r = scan.ranges_m[i];
    double range = 0.0;
    length_scratch_[i] = 0.0;
    if (std::isnan(r) || r < scan.range_min_m) {
      kind_scratch_[i] = kBeamIgnored;
      ++result.beams_ignored;
      continue;
    }
    if (r <= scan.range_max_m) {
      kind_scratch_[i] = kBeamHit;
      range = r;
    } else {
      kind_scratch_[i] = kBeamClear;
      range = scan.range_max_m;
    }
    ++result.beams_used;
    const double dx = cy * cos_[i] - sy * sin_[i], dy = sy * cos_[i] + cy * sin_[i];
    const Eigen::Vector2d end(origin.x() + range * dx, origin.y() + range * dy);
    end_scratch_[i] = end;
    length_scratch_[i] = range;
    lo = lo.cwiseMin(end);
    hi = hi.cwiseMax(end);
  }
  if (options_.grow_on_demand) {
    result.grew = grow_to_cover(lo, hi, options_.grow_margin_m);
  } else if (grid_.width == 0) {
    throw Error("occupancy grid: no bounds and grow_on_demand is off");
  }

  const unsigned w = static_cast<unsigned>(grid_.width), h = static_cast<unsigned>(grid_.height);
  std::size_t updated = 0;
  auto inside = [&](const geometry::Cell& c) {
    return static_cast<unsigned>(c.x) < w && static_cast<unsigned>(c.y) < h;
  };
  BlockMasks* const blocks = blocks_.data();
  // End cells (the hits' cells' loads issued ahead: they are far apart in memory).
  cell_scratch_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (kind_scratch_[i] == kBeamIgnored) continue;
    const geometry::Cell c = grid_.cell_of(end_scratch_[i]);
    cell_scratch_[i] = c;
    if (kind_scratch_[i] == kBeamHit && inside(c)) {
      __builtin_prefetch(cells_.data() + static_cast<std::size_t>(c.y) * w + c.x, 1);
    }
  }
  // Hits first: they take precedence over misses of the same scan.
  for (std::size_t i = 0; i < n; ++i) {
    if (kind_scratch_[i] != kBeamHit) continue;
    const geometry::Cell c = cell_scratch_[i];
    if (!inside(c)) continue;
    const unsigned x = static_cast<unsigned>(c.x), y = static_cast<unsigned>(c.y);
    const std::size_t b = block_of(x, y);
    const std::uint64_t bit = bit_of(x, y);
    if (blocks[b].done & bit) continue;
    if (blocks[b].done == 0) touched_blocks_.push_back(static_cast<std::uint32_t>(b));
    blocks[b].done |= bit;
    blocks[b].live |= bit;  // a hit lifts the log-odds off the lower clamp
    update_cell(y * w + x, hit_);
    ++updated;
  }
  const double inv_res = 1.0 / grid_.resolution;
  const double ux = (origin.x() - grid_.origin_x) * inv_res;
  const double uy = (origin.y() - grid_.origin_y) * inv_res;
  const geometry::Cell start = grid_.cell_of(origin);
  PackedCell* const pc = cells_.data();
  const double angle_step = std::abs(scan.angle_increment_rad);
  // Distance (m) from the sensor within which beam i's cells are all crossed by the beams it
  // sits between: beams 0, n - 1 and every 64th are traversed whole; beam i = odd * 2^k lies
  // between i - 2^k and i + 2^k (or n - 1), both coarser. A cell whose farthest point is nearer
  // than D (cells) subtends more than 2 asin(0.5 / D) > 1 / D rad, so when the neighbours'
  // angular gap is below 1 / D, one of them passes through the cell's interior; it does so
  // before ending when both are longer than D.
  auto covered_m = [&](std::size_t i) -> double {
    if (i % 64 == 0 || i + 1 >= n || !(angle_step > 0.0)) return 0.0;
    const std::size_t half = i & (~i + 1);
    const std::size_t l = i - half, r = std::min(i + half, n - 1);
    const double gap_rad = static_cast<double>(r - l) * angle_step;
    const double angular_m = 0.999 * grid_.resolution / gap_rad;
    const double neighbours_m =
        std::min(length_scratch_[l], length_scratch_[r]) - 0.01 * grid_.resolution;
    return std::min(angular_m, neighbours_m);
  };
  std::size_t visited = 0, skipped = 0;
  // Cells a miss changes, collected first and updated after the traversal.
  std::size_t miss_count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (kind_scratch_[i] == kBeamIgnored) continue;
    const geometry::Cell end = cell_scratch_[i];
    if (!inside(start) || !inside(end)) {
      // Partly outside the grid: the general traversal with a bounds check per cell.
      traverse_ray(grid_, origin, end_scratch_[i], [&](const geometry::Cell& c) {
        if (c == end) return false;  // the end cell: a hit (done above) or the range limit
        ++visited;
        if (!inside(c)) return true;
        const unsigned x = static_cast<unsigned>(c.x), y = static_cast<unsigned>(c.y);
        BlockMasks& b = blocks[block_of(x, y)];
        const std::uint64_t bit = bit_of(x, y);
        if (!(b.live & ~b.done & bit)) return true;  // at the lower clamp, or updated already
        if (b.done == 0) touched_blocks_.push_back(static_cast<std::uint32_t>(&b - blocks));
        b.done |= bit;
        if (miss_count == misses_.size()) misses_.resize(2 * misses_.size() + 1024);
        misses_[miss_count++] = {
            y * w + x, static_cast<std::uint32_t>((&b - blocks) << 6 | ((y & 7) << 3) | (x & 7))};
        return true;
      });
      continue;
    }
    // Both end cells inside: so is every cell between them. The same stepping rule as
    // traverse_ray (x first on ties), on cell indices, the end cell excluded.
    const double vx = (end_scratch_[i].x() - grid_.origin_x) * inv_res;
    const double vy = (end_scratch_[i].y() - grid_.origin_y) * inv_res;
    const double dx = vx - ux, dy = vy - uy;
    const int sx_sign = end.x > start.x ? 1 : -1, sy_sign = end.y > start.y ? 1 : -1;
    // Start at the first cell that no coarser neighbour is sure to cross (see the header).
    geometry::Cell from = start;
    const double skip_m = covered_m(i) - 1.5 * grid_.resolution;
    if (skip_m > 0.0) {
      const double length_m = length_scratch_[i];
      if (skip_m >= length_m) continue;  // every cell before the end is covered
      const double f = skip_m / length_m;
      from.x = static_cast<int>(std::floor(ux + f * dx));
      from.y = static_cast<int>(std::floor(uy + f * dy));
      // Between the end cells despite rounding.
      if ((end.x - from.x) * sx_sign < 0) from.x = end.x;
      if ((from.x - start.x) * sx_sign < 0) from.x = start.x;
      if ((end.y - from.y) * sy_sign < 0) from.y = end.y;
      if ((from.y - start.y) * sy_sign < 0) from.y = start.y;
    }
    // The traversal of traverse_ray (x first on ties; t at a boundary computed from its
    // coordinate), the end cell excluded, on two levels. Blocks with nothing left to update (every
    // cell at the lower clamp or updated already this scan) are crossed as a traversal of the
    // block grid: block boundaries are cell boundaries with the same t, so it takes the blocks in
    // the cells' order. In a block with something to update, the cell where the beam entered is
    // found from the entry t (the cells' boundaries passed before it: a monotone test), then the
    // beam steps cell by cell.
    const int end_bx = end.x >> kBlockShift, end_by = end.y >> kBlockShift;
    const double inv_dx = end.x != from.x ? 1.0 / dx : 0.0;
    const double inv_dy = end.y != from.y ? 1.0 / dy : 0.0;
    const double bstep_x = sx_sign, bstep_y = sy_sign;
    const long step_x = sx_sign;
    const long step_y = sy_sign > 0 ? static_cast<long>(w) : -static_cast<long>(w);
    const int bit_step_y = 8 * sy_sign;
    // t of the cell boundary crossed to enter column cx / row cy.
    auto t_enter_x = [&](int cx) { return (cx + (sx_sign > 0 ? 0 : 1) - ux) * inv_dx; };
    auto t_enter_y = [&](int cy) { return (cy + (sy_sign > 0 ? 0 : 1) - uy) * inv_dy; };
    MissEntry* out = misses_.data();
    std::size_t miss_capacity = misses_.size();
    int x = from.x, y = from.y;                        // the cell (valid when `exact`)
    int bx = x >> kBlockShift, by = y >> kBlockShift;  // its block
    bool exact = true;
    bool entered_x = false;  // the last block crossing was through an x boundary, at t_entry
    double t_entry = 0.0;
    for (;;) {
      const std::size_t b = static_cast<std::size_t>(by) * blocks_w_ + static_cast<unsigned>(bx);
      std::uint64_t done = blocks[b].done;
      std::uint64_t pending = blocks[b].live & ~done;
      if (pending != 0) {
        if (!exact) {
          // The cell where the beam entered this block: one coordinate from the crossing, the
          // other the farthest cell whose entry boundary comes before t_entry (x first on ties).
          const int lo_x = bx << kBlockShift, lo_y = by << kBlockShift;
          if (entered_x) {
            x = sx_sign > 0 ? lo_x : lo_x + kBlockMask;
            // Rows of this block between from.y and end.y, in beam order.
            int first = sy_sign > 0 ? std::max(lo_y, from.y) : std::min(lo_y + kBlockMask, from.y);
            int last = sy_sign > 0 ? std::min(lo_y + kBlockMask, end.y) : std::max(lo_y, end.y);
            int c = first;
            while (c != last && t_enter_y(c + sy_sign) < t_entry) c += sy_sign;
            y = c;
          } else {
            y = sy_sign > 0 ? lo_y : lo_y + kBlockMask;
            int first = sx_sign > 0 ? std::max(lo_x, from.x) : std::min(lo_x + kBlockMask, from.x);
            int last = sx_sign > 0 ? std::min(lo_x + kBlockMask, end.x) : std::max(lo_x, end.x);
            int c = first;
            while (c != last && t_enter_x(c + sx_sign) <= t_entry) c += sx_sign;
            x = c;
          }
          exact = true;
        }
        int left_x = std::abs(end.x - x), left_y = std::abs(end.y - y);
        if (left_x + left_y == 0) break;  // entered the block at the end cell
        const int in_x = sx_sign > 0 ? kBlockMask - (x & kBlockMask) : (x & kBlockMask);
        const int in_y = sy_sign > 0 ? kBlockMask - (y & kBlockMask) : (y & kBlockMask);
        // Only cells in the box from this cell to the block's far corner or the end cell.
        const int lx = x & kBlockMask, ly = y & kBlockMask;
        const int kx = std::min(left_x, in_x), ky = std::min(left_y, in_y);
        const int x0 = sx_sign > 0 ? lx : lx - kx, y0 = sy_sign > 0 ? ly : ly - ky;
        const std::uint64_t cols = ((0xffu >> (kBlockMask - kx)) << x0) * kRowRepeat;
        const std::uint64_t rows = (~std::uint64_t{0} >> (8 * (kBlockMask - ky))) << (8 * y0);
        pending &= cols & rows;
        if (pending != 0) {
          // Cell by cell until the beam leaves the block, ends, or nothing is left to update
          // here; only cells with their bit in `pending` touch memory.
          const std::uint64_t done_before = done;
          double bound_x = x + (sx_sign > 0 ? 1 : 0), bound_y = y + (sy_sign > 0 ? 1 : 0);
          double t_max_x = (bound_x - ux) * inv_dx, t_max_y = (bound_y - uy) * inv_dy;
          long idx = static_cast<long>(y) * static_cast<long>(w) + x;
          int bit = (ly << 3) | lx;
          int room_x = in_x, room_y = in_y;
          for (;;) {
            ++visited;
            if ((pending >> bit) & 1) {
              const std::uint64_t m = std::uint64_t{1} << bit;
              done |= m;
              pending &= ~m;
              if (miss_count == miss_capacity) {  // grow the list (rare)
                misses_.resize(2 * misses_.size() + 1024);
                out = misses_.data();
                miss_capacity = misses_.size();
              }
              __builtin_prefetch(pc + idx, 1);  // applied after the traversal
              out[miss_count++] = {static_cast<std::uint32_t>(idx),
                                   static_cast<std::uint32_t>(b << 6 | static_cast<unsigned>(bit))};
              if (pending == 0) break;  // the rest of the block: crossed whole
            }
            // Branch-free step (the axis is unpredictable); an exhausted axis is never chosen.
            const bool sx = (left_y == 0) | ((left_x != 0) & (t_max_x <= t_max_y));
            const int ax = sx, ay = !sx;
            idx += sx ? step_x : step_y;
            bit += sx ? sx_sign : bit_step_y;
            x += sx ? sx_sign : 0;
            y += sx ? 0 : sy_sign;
            left_x -= ax;
            left_y -= ay;
            room_x -= ax;
            room_y -= ay;
            bound_x += sx ? bstep_x : 0.0;
            bound_y += sx ? 0.0 : bstep_y;
            t_max_x = (bound_x - ux) * inv_dx;
            t_max_y = (bound_y - uy) * inv_dy;
            if ((left_x + left_y == 0) | (room_x < 0) | (room_y < 0)) break;
          }
          if (done != done_before) {
            if (done_before == 0) touched_blocks_.push_back(static_cast<std::uint32_t>(b));
            blocks[b].done = done;
          }
          if (left_x + left_y == 0) break;    // at the end cell
          if ((room_x < 0) | (room_y < 0)) {  // stepped into the next block: cell known
            bx = x >> kBlockShift;
            by = y >> kBlockShift;
            continue;
          }
        }
      }
      // Cross the rest of this block in one step.
      ++skipped;
      if (bx == end_bx && by == end_by) break;  // the beam ends in this block
      const double t_bx = ((bx + (sx_sign > 0 ? 1 : 0)) * 8.0 - ux) * inv_dx;
      const double t_by = ((by + (sy_sign > 0 ? 1 : 0)) * 8.0 - uy) * inv_dy;
      const bool cross_x = (bx != end_bx) & ((by == end_by) | (t_bx <= t_by));
      bx += cross_x ? sx_sign : 0;
      by += cross_x ? 0 : sy_sign;
      t_entry = cross_x ? t_bx : t_by;
      entered_x = cross_x;
      exact = false;
    }
  }
  // The misses, in traversal order (the cells' loads issued ahead: they are far apart in memory).
  {
    const float miss = miss_, lo_min = min_, occ = occupied_;
    const std::size_t count = miss_count;
    const MissEntry* const list = misses_.data();
    constexpr std::size_t kAhead = 16;
    for (std::size_t k = 0; k < count; ++k) {
      if (k + kAhead < count) __builtin_prefetch(pc + list[k + kAhead].index, 1);
      const std::uint32_t idx = list[k].index;
      PackedCell& c = pc[idx];
      const std::uint8_t old = c.state;
      float l = c.log_odds + miss;  // 0 while unknown
      l = l < lo_min ? lo_min : l;  // a miss only lowers the log-odds
      c.log_odds = l;
      if (l <= lo_min) {
        blocks[list[k].block_bit >> 6].live &= ~(std::uint64_t{1} << (list[k].block_bit & 63));
      }
      const std::uint8_t now = l >= occ ? kOccupiedByte : kFreeByte;
      c.state = now;
      if (now != old) record_change(idx);
    }
    updated += count;
  }
  // Leave every block's per-scan mask clear for the next scan.
  for (const std::uint32_t b : touched_blocks_) blocks[b].done = 0;
  touched_blocks_.clear();
  result.changed = changed_box_;
  result.cells_updated = updated;
  result.cells_visited = visited;
  result.blocks_skipped = skipped;
  return result;
}

MapFile OccupancyGrid::to_map_file(const MapFileOptions& options) const {
  std::vector<CellState> st(grid_.size());
  std::vector<float> occ(grid_.size());
  for (std::size_t i = 0; i < grid_.size(); ++i) {
    st[i] = static_cast<CellState>(states_[i]);
    occ[i] =
        st[i] == CellState::kUnknown
            ? 0.5f
            : static_cast<float>(1.0 / (1.0 + std::exp(-static_cast<double>(cells_[i].log_odds))));
  }
  MapFileOptions o = options;
  return make_map_file(grid_, std::move(st), std::move(occ), o);
}

}  // namespace coseek::mapping
