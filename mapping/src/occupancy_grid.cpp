#include "coseek/mapping/occupancy_grid.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include "coseek/core/error.hpp"
#include "coseek/mapping/ray_traversal.hpp"

// integrate() is also built for AVX2 with BMI (x86-64 with GCC or Clang) and picked at run time:
// the same operations (no FMA), so the same grid bit for bit, in fewer instructions.
#if defined(__x86_64__) && defined(__GNUC__)
#define COSEEK_GRID_AVX2 1
#else
#define COSEEK_GRID_AVX2 0
#endif

namespace coseek::mapping {
namespace {

float logit(double p) { return static_cast<float>(std::log(p / (1.0 - p))); }

constexpr std::uint8_t kBeamIgnored = 0, kBeamHit = 1, kBeamClear = 2;
constexpr std::uint8_t kPlanNone = 0, kPlanClipped = 1, kPlanWalk = 2;
constexpr std::uint8_t kUnknownByte = static_cast<std::uint8_t>(CellState::kUnknown);
constexpr std::uint8_t kFreeByte = static_cast<std::uint8_t>(CellState::kFree);
constexpr std::uint8_t kOccupiedByte = static_cast<std::uint8_t>(CellState::kOccupied);
constexpr int kBlockMask = 7;                                // 8 x 8 cells per block
constexpr std::uint64_t kRowRepeat = 0x0101010101010101ull;  // one bit per row of a block

// Bit of cell (x, y) in its block's masks.
inline std::uint64_t bit_of(unsigned x, unsigned y) {
  return std::uint64_t{1} << (((y & kBlockMask) << 3) | (x & kBlockMask));
}

constexpr double kBoundaryMargin = 1e-6;  // cells

// Bits lo .. hi (0 <= lo <= hi <= 7) of every row of a block's mask / rows lo .. hi whole.
inline std::uint64_t columns_between(int lo, int hi) {
  return ((std::uint64_t{2} << hi) - (std::uint64_t{1} << lo)) * kRowRepeat;
}
inline std::uint64_t rows_between(int lo, int hi) {
  return (~std::uint64_t{0} << (8 * lo)) & (~std::uint64_t{0} >> (8 * (7 - hi)));
}

// One axis of a beam in cell units: from cell f to cell e in direction kS (+1 / -1), the origin
// u, the extent d and 1 / d (0 when f == e) as in traverse_ray.
template <int kS>
struct BeamAxis {
  int f, e;
  double u, inv_d, d;
  // t of the boundary the beam crosses leaving cell c, from its coordinate (as traverse_ray).
  [[nodiscard]] double t_leaving(int c) const {
    return (static_cast<double>(kS > 0 ? c + 1 : c) - u) * inv_d;
  }
  // The beam's cell along this axis at parameter t of a boundary of the other axis: the
  // boundaries of this axis crossed by then are those with t_b < t (kStrict: this is y, as x
  // steps first on ties) or t_b <= t (this is x), clamped to the beam's cells. Away from a
  // boundary it is the line's cell: the rounding of t and of the line's coordinate (a few ulps of
  // coordinates below 2^26 cells) stays below 1e-7 cells, inside the margin.
  template <bool kStrict>
  [[nodiscard]] int cell_at(double t) const {
    const double p = u + t * d;
    const int ip = static_cast<int>(p);
    const double frac = p - ip;
    int c = ip;
    if (__builtin_expect(!(frac > kBoundaryMargin && frac < 1.0 - kBoundaryMargin), 0)) {
      c = near_boundary<kStrict>(t, frac > 0.5 ? ip + 1 : ip);
    }
    const int lo = kS > 0 ? f : e, hi = kS > 0 ? e : f;
    return c < lo ? lo : (c > hi ? hi : c);
  }
  // cell_at when the line is within the margin of boundary b: the exact comparison.
  template <bool kStrict>
  [[nodiscard]] __attribute__((noinline)) int near_boundary(double t, int b) const {
    const double tb = (static_cast<double>(b) - u) * inv_d;
    const bool crossed = kStrict ? tb < t : tb <= t;
    return (kS > 0) == crossed ? b : b - 1;  // crossing b enters cell b (kS > 0) or b - 1
  }
};

// The cells of one beam that a miss changes, listed block by block (see integrate()).
template <typename Block, typename Entry, typename Cell>
struct BlockWalk {
  Block* blocks;
  std::size_t blocks_w;
  unsigned w;
  const Cell* cells;
  std::vector<Entry>* list;
  std::size_t miss_count, visited, skipped;
  std::vector<std::uint32_t>* touched;

  // kXMajor: `ma` is x (the axis with more steps) and `mi` is y; else the other way round.
  template <bool kXMajor, int kSa, int kSb>
  __attribute__((always_inline)) inline void run(const BeamAxis<kSa>& ma, const BeamAxis<kSb>& mi) {
    constexpr bool kMajorStrict = !kXMajor, kMinorStrict = kXMajor;  // y boundaries are strict
    const int c_end = ma.e >> 3;
    int m_in = mi.f;  // the minor cell where the beam enters the current block column
    for (int c = ma.f >> 3;; c += kSa) {
      // The beam's major cells in block column c, in beam order, and its minor cell leaving it.
      const int a_first = c == (ma.f >> 3) ? ma.f : (kSa > 0 ? c << 3 : (c << 3) + 7);
      const int a_last = c == c_end ? ma.e : (kSa > 0 ? (c << 3) + 7 : c << 3);
      const int m_out = c == c_end ? mi.e : mi.template cell_at<kMinorStrict>(ma.t_leaving(a_last));
      const int cb_end = m_out >> 3;
      for (int cb = m_in >> 3;; cb += kSb) {
        const std::size_t b = kXMajor ? static_cast<std::size_t>(cb) * blocks_w + c
                                      : static_cast<std::size_t>(c) * blocks_w + cb;
        std::uint64_t pending = blocks[b].live & ~blocks[b].done;
        if (pending == 0) {
          ++skipped;
        } else {
          const std::uint64_t done_before = blocks[b].done;
          std::uint64_t done = done_before;
          // The beam's minor lines in this block, each with its run of major cells.
          const int l_first = cb == (m_in >> 3) ? m_in : (kSb > 0 ? cb << 3 : (cb << 3) + 7);
          const int l_last = cb == cb_end ? m_out : (kSb > 0 ? (cb << 3) + 7 : cb << 3);
          // Only cells in the box of the beam's cells here: often none of the pending ones.
          {
            const int a_lo = (kSa > 0 ? a_first : a_last) & 7,
                      a_hi = (kSa > 0 ? a_last : a_first) & 7;
            const int l_lo = (kSb > 0 ? l_first : l_last) & 7,
                      l_hi = (kSb > 0 ? l_last : l_first) & 7;
            pending &= kXMajor ? columns_between(a_lo, a_hi) & rows_between(l_lo, l_hi)
                               : columns_between(l_lo, l_hi) & rows_between(a_lo, a_hi);
          }
          int enter = pending == 0 ? 0
                      : l_first == m_in
                          ? a_first
                          : ma.template cell_at<kMajorStrict>(mi.t_leaving(l_first - kSb));
          for (int l = l_first; pending != 0; l += kSb) {
            int leave = l == m_out ? a_last : ma.template cell_at<kMajorStrict>(mi.t_leaving(l));
            const int next_enter = leave;
            bool empty = false;
            if (l == mi.e && leave == ma.e) {  // the end cell gets no miss
              empty = leave == enter;
              leave -= kSa;
            }
            if (!empty) {
              const int lo = (kSa > 0 ? enter : leave) & 7, hi = (kSa > 0 ? leave : enter) & 7;
              const int line = l & 7;
              visited += static_cast<std::size_t>(hi - lo + 1);
              const std::uint64_t run = kXMajor
                                            ? columns_between(lo, hi) & rows_between(line, line)
                                            : columns_between(line, line) & rows_between(lo, hi);
              std::uint64_t todo = run & pending;
              if (todo != 0) {
                pending &= ~todo;
                done |= todo;
                if (miss_count + 8 > list->size()) list->resize(2 * list->size() + 1024);
                Entry* const out = list->data();
                const unsigned bx = kXMajor ? c : cb, by = kXMajor ? cb : c;
                const std::uint32_t base_idx = (by << 3) * w + (bx << 3);
                do {
                  const int bit = kSa > 0 ? __builtin_ctzll(todo) : 63 - __builtin_clzll(todo);
                  todo &= ~(std::uint64_t{1} << bit);
                  const std::uint32_t idx = base_idx + (bit >> 3) * w + (bit & 7);
                  __builtin_prefetch(cells + idx, 1);  // applied after the traversal
                  out[miss_count++] = {idx, static_cast<std::uint32_t>(b << 6 | bit)};
                } while (todo != 0);
              }
            }
            // Later lines hold none of this line's cells: done when none of theirs is pending.
            pending &= ~(kXMajor ? rows_between(l & 7, l & 7) : columns_between(l & 7, l & 7));
            if (l == l_last || pending == 0) break;
            enter = next_enter;
          }
          if (done != done_before) {
            if (done_before == 0) touched->push_back(static_cast<std::uint32_t>(b));
            blocks[b].done = done;
          } else {
            ++skipped;
          }
        }
        if (cb == cb_end) break;
      }
      if (c == c_end) break;
      m_in = m_out;
    }
  }
};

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
#if COSEEK_GRID_AVX2
  // COSEEK_GRID_KERNELS=baseline keeps the baseline build (to compare the two: same grid).
  __builtin_cpu_init();
  const char* kernels = std::getenv("COSEEK_GRID_KERNELS");
  avx2_kernels_ = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("bmi") &&
                  __builtin_cpu_supports("bmi2") && __builtin_cpu_supports("lzcnt") &&
                  __builtin_cpu_supports("popcnt") &&
                  !(kernels != nullptr && std::string(kernels) == "baseline");
#endif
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
#if COSEEK_GRID_AVX2
  if (avx2_kernels_) return integrate_avx2(scan);
#endif
  return integrate_scan(scan);
}

#if COSEEK_GRID_AVX2
__attribute__((target("avx2,bmi,bmi2,lzcnt,popcnt"))) ScanUpdate OccupancyGrid::integrate_avx2(
    const LaserScan& scan) {
  return integrate_scan(scan);
}
#endif

// The scan's box: the sensor and every beam's end point (world, m).
struct OccupancyGrid::ScanBox {
  double lo_x, lo_y, hi_x, hi_y;
};

// The scan's geometry once the grid covers it: the grid's size, the sensor (world, in cell units
// relative to the grid's origin as traverse_ray has it, and its cell).
struct OccupancyGrid::ScanFrame {
  unsigned w, h;
  Eigen::Vector2d origin;
  double inv_res, ux, uy;
  geometry::Cell start;
  [[nodiscard]] bool inside(const geometry::Cell& c) const {
    return static_cast<unsigned>(c.x) < w && static_cast<unsigned>(c.y) < h;
  }
};

// What the traversals count: the misses listed, the cells of the runs computed, the block
// crossings with nothing listed.
struct OccupancyGrid::WalkCounts {
  std::size_t miss_count = 0, visited = 0, skipped = 0;
};

// integrate()'s body in stages, each always inlined so that both builds compile one body: the
// beams' ends, the grid grown to cover them, the block masks fetched ahead, the hits, every beam's
// traversal planned, the beams traversed (the misses listed), the misses applied.
__attribute__((always_inline)) inline ScanUpdate OccupancyGrid::integrate_scan(
    const LaserScan& scan) {
  ScanUpdate result;
  changed_.clear();
  changed_box_ = CellBox{};
  ensure_direction_table(scan);
  const std::size_t n = scan.ranges_m.size();
  const ScanBox box = compute_beam_ends(scan, result);
  if (options_.grow_on_demand) {
    result.grew = grow_to_cover({box.lo_x, box.lo_y}, {box.hi_x, box.hi_y}, options_.grow_margin_m);
  } else if (grid_.width == 0) {
    throw Error("occupancy grid: no bounds and grow_on_demand is off");
  }
  ScanFrame frame;
  frame.w = static_cast<unsigned>(grid_.width);
  frame.h = static_cast<unsigned>(grid_.height);
  prefetch_block_masks(box, frame);
  std::size_t updated = apply_hits(n, frame);
  frame.origin = scan.world_T_laser.position();
  frame.inv_res = 1.0 / grid_.resolution;
  frame.ux = (frame.origin.x() - grid_.origin_x) * frame.inv_res;
  frame.uy = (frame.origin.y() - grid_.origin_y) * frame.inv_res;
  frame.start = grid_.cell_of(frame.origin);
  plan_beams(scan, frame);
  WalkCounts counts;
  traverse_beams(n, frame, counts);
  updated += apply_misses(counts.miss_count);
  // Leave every block's per-scan mask clear for the next scan.
  BlockMasks* const blocks = blocks_.data();
  for (const std::uint32_t b : touched_blocks_) blocks[b].done = 0;
  touched_blocks_.clear();
  result.changed = changed_box_;
  result.cells_updated = updated;
  result.cells_visited = counts.visited;
  result.blocks_skipped = counts.skipped;
  return result;
}

// Per beam, without branches: its kind, length (m) and end point. An ignored beam (NaN, or below
// range_min) gets length 0 and ends at the origin, which leaves the box as it is. Counts the used
// and the ignored beams.
__attribute__((always_inline)) inline OccupancyGrid::ScanBox OccupancyGrid::compute_beam_ends(
    const LaserScan& scan, ScanUpdate& result) {
  const std::size_t n = scan.ranges_m.size();
  const geometry::Pose2& pose = scan.world_T_laser;
  const Eigen::Vector2d origin = pose.position();
  const double cy = std::cos(pose.yaw), sy = std::sin(pose.yaw);
  kind_scratch_.resize(n);
  length_scratch_.resize(n);
  end_x_.resize(n);
  end_y_.resize(n);
  cell_scratch_.resize(n);
  const double ox = origin.x(), oy = origin.y();
  const double range_min = scan.range_min_m, range_max = scan.range_max_m;
  const float* const ranges = scan.ranges_m.data();
  std::uint8_t* const kind = kind_scratch_.data();
  double* const length = length_scratch_.data();
  double* const end_x = end_x_.data();
  double* const end_y = end_y_.data();
  const double* const cos_b = cos_.data();
  const double* const sin_b = sin_.data();
  double lo_x = ox, lo_y = oy, hi_x = ox, hi_y = oy;
  std::size_t ignored = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = ranges[i];
    const bool used = r >= range_min;  // false for NaN
    const bool hit = r <= range_max;   // else no return (+inf) or beyond range_max
    const double range = used ? (hit ? r : range_max) : 0.0;
    kind[i] = used ? (hit ? kBeamHit : kBeamClear) : kBeamIgnored;
    ignored += used ? 0 : 1;
    const double dx = cy * cos_b[i] - sy * sin_b[i], dy = sy * cos_b[i] + cy * sin_b[i];
    const double x = ox + range * dx, y = oy + range * dy;
    length[i] = range;
    end_x[i] = x;
    end_y[i] = y;
    lo_x = std::min(lo_x, x);
    lo_y = std::min(lo_y, y);
    hi_x = std::max(hi_x, x);
    hi_y = std::max(hi_y, y);
  }
  result.beams_ignored = ignored;
  result.beams_used = n - ignored;
  return {lo_x, lo_y, hi_x, hi_y};
}

// The block masks of the scan's box, loads issued ahead when they fill at most 4,096 cache lines:
// between scans other work evicts them, and the traversal meets them one beam at a time.
__attribute__((always_inline)) inline void OccupancyGrid::prefetch_block_masks(const ScanBox& box,
                                                                               const ScanFrame& f) {
  const BlockMasks* const blocks = blocks_.data();
  const geometry::Cell a = grid_.cell_of({box.lo_x, box.lo_y});
  const geometry::Cell b = grid_.cell_of({box.hi_x, box.hi_y});
  const int bw = static_cast<int>(blocks_w_), bh = static_cast<int>((f.h + 7) >> 3);
  const int bx0 = std::clamp(a.x >> 3, 0, bw - 1), bx1 = std::clamp(b.x >> 3, 0, bw - 1);
  const int by0 = std::clamp(a.y >> 3, 0, bh - 1), by1 = std::clamp(b.y >> 3, 0, bh - 1);
  constexpr int kPerLine = 64 / sizeof(BlockMasks);
  if (bw > 0 && bh > 0 && (by1 - by0 + 1) * ((bx1 - bx0) / kPerLine + 1) <= 4096) {
    for (int by = by0; by <= by1; ++by) {
      const BlockMasks* const row = blocks + static_cast<std::size_t>(by) * blocks_w_;
      for (int bx = bx0; bx <= bx1 + kPerLine - 1; bx += kPerLine) {
        __builtin_prefetch(row + std::min(bx, bx1), 1);
      }
    }
  }
}

// The end cells (the hits' cells' loads issued ahead: they are far apart in memory), then the
// hits, before any miss: they take precedence over misses of the same scan. Returns the hits
// applied (one per cell).
__attribute__((always_inline)) inline std::size_t OccupancyGrid::apply_hits(std::size_t n,
                                                                            const ScanFrame& f) {
  const std::uint8_t* const kind = kind_scratch_.data();
  const double* const end_x = end_x_.data();
  const double* const end_y = end_y_.data();
  BlockMasks* const blocks = blocks_.data();
  const unsigned w = f.w;
  for (std::size_t i = 0; i < n; ++i) {
    if (kind[i] == kBeamIgnored) continue;
    const geometry::Cell c = grid_.cell_of({end_x[i], end_y[i]});
    cell_scratch_[i] = c;
    if (kind[i] == kBeamHit && f.inside(c)) {
      __builtin_prefetch(cells_.data() + static_cast<std::size_t>(c.y) * w + c.x, 1);
    }
  }
  std::size_t updated = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (kind[i] != kBeamHit) continue;
    const geometry::Cell c = cell_scratch_[i];
    if (!f.inside(c)) continue;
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
  return updated;
}

// Each beam's traversal planned first, in one pass (their divisions then overlap instead of
// waiting between the traversals' unpredictable branches): not at all, clipped (partly outside
// the grid), or walked from the first cell that no coarser neighbour is sure to cross.
__attribute__((always_inline)) inline void OccupancyGrid::plan_beams(const LaserScan& scan,
                                                                     const ScanFrame& f) {
  const std::size_t n = scan.ranges_m.size();
  const std::uint8_t* const kind = kind_scratch_.data();
  const double* const length = length_scratch_.data();
  const double* const end_x = end_x_.data();
  const double* const end_y = end_y_.data();
  const double inv_res = f.inv_res, ux = f.ux, uy = f.uy;
  const geometry::Cell start = f.start;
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
    const double neighbours_m = std::min(length[l], length[r]) - 0.01 * grid_.resolution;
    return std::min(angular_m, neighbours_m);
  };
  plan_scratch_.resize(n);
  BeamPlan* const plan = plan_scratch_.data();
  const bool start_inside = f.inside(start);
  for (std::size_t i = 0; i < n; ++i) {
    BeamPlan& p = plan[i];
    p.how = kPlanNone;
    if (kind[i] == kBeamIgnored) continue;
    const geometry::Cell end = cell_scratch_[i];
    if (!start_inside || !f.inside(end)) {
      p.how = kPlanClipped;  // partly outside the grid
      continue;
    }
    // Both end cells inside: so is every cell between them.
    const double vx = (end_x[i] - grid_.origin_x) * inv_res;
    const double vy = (end_y[i] - grid_.origin_y) * inv_res;
    const double dx = vx - ux, dy = vy - uy;
    const int sx_sign = end.x > start.x ? 1 : -1, sy_sign = end.y > start.y ? 1 : -1;
    // Start at the first cell that no coarser neighbour is sure to cross (see above).
    geometry::Cell from = start;
    const double skip_m = covered_m(i) - 1.5 * grid_.resolution;
    if (skip_m > 0.0) {
      const double length_m = length[i];
      if (skip_m >= length_m) continue;  // every cell before the end is covered
      const double frac = skip_m / length_m;
      from.x = static_cast<int>(std::floor(ux + frac * dx));
      from.y = static_cast<int>(std::floor(uy + frac * dy));
      // Between the end cells despite rounding.
      if ((end.x - from.x) * sx_sign < 0) from.x = end.x;
      if ((from.x - start.x) * sx_sign < 0) from.x = start.x;
      if ((end.y - from.y) * sy_sign < 0) from.y = end.y;
      if ((from.y - start.y) * sy_sign < 0) from.y = start.y;
    }
    p.how = kPlanWalk;
    p.from_x = from.x;
    p.from_y = from.y;
    p.dx = dx;
    p.dy = dy;
    p.inv_dx = end.x != from.x ? 1.0 / dx : 0.0;
    p.inv_dy = end.y != from.y ? 1.0 / dy : 0.0;
  }
}

// Every planned beam traversed in beam order: its cells a miss changes are listed in misses_ (to
// be updated after the traversal) and marked done in their blocks.
__attribute__((always_inline)) inline void OccupancyGrid::traverse_beams(std::size_t n,
                                                                         const ScanFrame& f,
                                                                         WalkCounts& counts) {
  std::size_t miss_count = 0, visited = 0, skipped = 0;
  const BeamPlan* const plan = plan_scratch_.data();
  for (std::size_t i = 0; i < n; ++i) {
    const BeamPlan& p = plan[i];
    if (p.how == kPlanNone) continue;
    const geometry::Cell end = cell_scratch_[i];
    if (p.how == kPlanClipped) {
      list_clipped_misses(i, end, f, miss_count, visited);
    } else {
      walk_beam(p, end, f, miss_count, visited, skipped);
    }
  }
  counts.miss_count = miss_count;
  counts.visited = visited;
  counts.skipped = skipped;
}

// A beam partly outside the grid: the general traversal with a bounds check per cell.
__attribute__((always_inline)) inline void OccupancyGrid::list_clipped_misses(
    std::size_t i, const geometry::Cell& end, const ScanFrame& f, std::size_t& miss_count,
    std::size_t& visited) {
  BlockMasks* const blocks = blocks_.data();
  const unsigned w = f.w;
  traverse_ray(
      grid_, f.origin, Eigen::Vector2d(end_x_[i], end_y_[i]), [&](const geometry::Cell& c) {
        if (c == end) return false;  // the end cell: a hit (done above) or the range limit
        ++visited;
        if (!f.inside(c)) return true;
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
}

// A beam inside the grid, walked from its planned start cell: the traversal of traverse_ray (x
// first on ties; t at a boundary computed from its coordinate, never accumulated), the end cell
// excluded, computed per 8 x 8 block instead of stepped. The beam's cells are a monotone
// staircase: the cell after k steps along one axis and j along the other. With t of every
// boundary exact, step k in x comes before step j in y exactly when t_x(k) <= t_y(j) (ties to
// x), so the row reached at any x boundary is a count of y boundaries, and the other way round.
// The beam goes through the block columns of its major axis; in each the rows (minor) it spans
// follow from one count at the column's far boundary, and the blocks there are looked at; in a
// block with cells a miss would still change, each of the beam's minor lines gives the run of
// major cells it holds (one more count), and only the cells of those runs with their bit set are
// listed, in beam order.
__attribute__((always_inline)) inline void OccupancyGrid::walk_beam(
    const BeamPlan& p, const geometry::Cell& end, const ScanFrame& f, std::size_t& miss_count,
    std::size_t& visited, std::size_t& skipped) {
  BlockWalk<BlockMasks, MissEntry, PackedCell> walk{blocks_.data(), blocks_w_, f.w,
                                                    cells_.data(),  &misses_,  miss_count,
                                                    visited,        skipped,   &touched_blocks_};
  const BeamAxis<1> xp{p.from_x, end.x, f.ux, p.inv_dx, p.dx};
  const BeamAxis<-1> xn{p.from_x, end.x, f.ux, p.inv_dx, p.dx};
  const BeamAxis<1> yp{p.from_y, end.y, f.uy, p.inv_dy, p.dy};
  const BeamAxis<-1> yn{p.from_y, end.y, f.uy, p.inv_dy, p.dy};
  const geometry::Cell start = f.start;
  const int quadrant = (end.x > start.x ? 0 : 1) | (end.y > start.y ? 0 : 2);
  if (std::abs(end.x - p.from_x) >= std::abs(end.y - p.from_y)) {
    switch (quadrant) {
      case 0:
        walk.run<true>(xp, yp);
        break;
      case 1:
        walk.run<true>(xn, yp);
        break;
      case 2:
        walk.run<true>(xp, yn);
        break;
      default:
        walk.run<true>(xn, yn);
        break;
    }
  } else {
    switch (quadrant) {
      case 0:
        walk.run<false>(yp, xp);
        break;
      case 1:
        walk.run<false>(yp, xn);
        break;
      case 2:
        walk.run<false>(yn, xp);
        break;
      default:
        walk.run<false>(yn, xn);
        break;
    }
  }
  miss_count = walk.miss_count;
  visited = walk.visited;
  skipped = walk.skipped;
}

// The listed misses, in traversal order (the cells' loads issued ahead: they are far apart in
// memory). Returns how many were applied.
__attribute__((always_inline)) inline std::size_t OccupancyGrid::apply_misses(std::size_t count) {
  PackedCell* const pc = cells_.data();
  BlockMasks* const blocks = blocks_.data();
  const float miss = miss_, lo_min = min_, occ = occupied_;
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
    // At the lower clamp now: no later miss changes it (branch-free: it is unpredictable).
    const std::uint64_t clamped = l <= lo_min;
    blocks[list[k].block_bit >> 6].live &= ~(clamped << (list[k].block_bit & 63));
    const std::uint8_t now = l >= occ ? kOccupiedByte : kFreeByte;
    c.state = now;
    if (now != old) record_change(idx);
  }
  return count;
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
