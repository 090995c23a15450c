#pragma once
// Travel times by the Fast Marching Method (thesis 3.2, equations 3.1-3.4): the first-order
// upwind discretisation of the Eikonal equation 1 = F |grad T| on a Grid2, cells Unknown /
// Narrow Band / Frozen, an optional second-order stencil, and incremental update after map
// changes that resumes from the stored narrow band and equals a fresh solve (docs/fmm.md).
//
// Times are in seconds, speeds in m/s, positions in world coordinates of the grid. Cells are
// 4-connected (the upwind stencil); a cell is passable when its speed is > 0.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <new>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "coseek/geometry/grid2.hpp"

namespace coseek::geometry {

inline constexpr double kInfiniteTime = std::numeric_limits<double>::infinity();

namespace detail {
// An allocator whose value-initialisation leaves the element unwritten, so that resize() of a
// large array costs no fill pass when every element is written afterwards anyway.
template <class T>
struct UninitAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = UninitAllocator<U>;
  };
  UninitAllocator() = default;
  template <class U>
  UninitAllocator(const UninitAllocator<U>& /*other*/) noexcept {}
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
template <class T>
using UninitVector = std::vector<T, UninitAllocator<T>>;
}  // namespace detail

// What a map says about a cell.
enum class Occupancy : std::uint8_t { kFree = 0, kOccupied = 1, kUnknown = 2 };

struct SpeedOptions {
  double nominal_speed_mps = 1.0;  // speed in free cells
  // Occupied cells are grown by this radius (the robot's fields); 0 = no inflation. A cell is
  // blocked when its centre lies within the radius of an occupied cell's centre.
  double inflation_radius_m = 0.0;
  bool unknown_passable = false;   // false: unknown cells are impassable
  double unknown_speed_mps = 0.3;  // speed in unknown cells when unknown_passable
};

// Speed per cell computed from occupancy (with inflation); keeps per-cell blocker counts so that
// occupancy changes update the speeds locally.
class SpeedMap {
 public:
  struct Change {
    Cell cell;
    Occupancy occupancy = Occupancy::kFree;
  };

  SpeedMap() = default;
  SpeedMap(const Grid2& grid, std::vector<Occupancy> occupancy, const SpeedOptions& options = {});
  // Every cell free at the nominal speed.
  [[nodiscard]] static SpeedMap all_free(const Grid2& grid, const SpeedOptions& options = {});

  [[nodiscard]] const Grid2& grid() const { return grid_; }
  [[nodiscard]] const SpeedOptions& options() const { return options_; }
  [[nodiscard]] Occupancy occupancy(const Cell& c) const { return occupancy_[grid_.index(c)]; }
  [[nodiscard]] const std::vector<Occupancy>& occupancy() const { return occupancy_; }
  // Speed in m/s at a cell (row-major index); 0 = impassable.
  [[nodiscard]] double speed_mps(std::size_t index) const { return speed_[index]; }
  [[nodiscard]] double speed_mps(const Cell& c) const { return speed_[grid_.index(c)]; }
  [[nodiscard]] const std::vector<double>& speeds() const { return speed_; }
  [[nodiscard]] bool passable(const Cell& c) const {
    return grid_.contains(c) && speed_[grid_.index(c)] > 0.0;
  }
  // The smallest cell box holding every passable cell (inclusive corners); false when no cell is
  // passable. O(width + height): the map counts passable cells per row and per column.
  [[nodiscard]] bool passable_bounds(Cell* lo, Cell* hi) const;

  // Applies occupancy changes; returns the row-major indices whose speed changed (sorted, unique).
  std::vector<std::size_t> apply(const std::vector<Change>& changes);
  // Replaces the whole occupancy (same grid); returns the indices whose speed changed.
  std::vector<std::size_t> set_occupancy(const std::vector<Occupancy>& occupancy);

 private:
  [[nodiscard]] double speed_for(std::size_t index) const;
  void add_blocker(const Cell& c, int delta, std::vector<std::size_t>* touched);

  Grid2 grid_;
  SpeedOptions options_;
  std::vector<Occupancy> occupancy_;
  std::vector<double> speed_;
  std::vector<std::int32_t> blockers_;      // occupied cells within the inflation radius
  std::vector<Cell> disk_;                  // offsets within the inflation radius
  std::vector<std::int32_t> row_passable_;  // passable cells per row
  std::vector<std::int32_t> col_passable_;  // passable cells per column
};

// Where the wave starts (T = 0): world points and/or cells (a desk outline, a frontier). A point
// source starts at the distance from the point to its cell's centre (divided by the speed there).
struct FieldSources {
  std::vector<Eigen::Vector2d> points;
  std::vector<Cell> cells;
};

struct TravelTimeOptions {
  int order = 1;                      // 1: first-order upwind (eq. 3.1); 2: second-order stencil
  double max_time_s = kInfiniteTime;  // stop marching once the band passes this time
  std::vector<Cell> stop_at_cells;    // stop once all of these are frozen (or unreachable)
  // With a finite max_time_s, one passable speed, passable sources, order 1 and no
  // stop_at_cells: the frozen times are bit for bit those of the unbounded solve (its bucketed
  // march, stopped once past max_time_s), not those of the heap-ordered march, which agree up to
  // rounding only.
  bool match_unbounded = false;
  // Arrays over the box of passable cells, sources and targets only (the same results, bit for
  // bit, with less memory to fill and walk; docs/fmm.md). An update() that opens a cell beyond
  // the box first re-lays the arrays over the whole grid: leave it off for fields that are
  // updated as the map grows at its frontier.
  bool crop_to_passable = false;
};

// What an update did.
struct FieldUpdateStats {
  std::size_t changed_cells = 0;      // cells whose speed changed
  std::size_t invalidated_cells = 0;  // frozen cells reset because a slower cell fed them
  std::size_t reopened_cells = 0;     // frozen cells lowered by a shortcut
  bool fresh_solve = false;
};

class TravelTimeField {
 public:
  TravelTimeField() = default;
  // Solves from scratch. Sources outside the grid are ignored; sources need not be passable.
  TravelTimeField(const SpeedMap& speeds, FieldSources sources, TravelTimeOptions options = {});
  // Hands the field's arrays to a per-thread pool that the next fields of this thread take
  // their arrays from (no fresh allocation and page faults per solve).
  ~TravelTimeField();

  TravelTimeField(const TravelTimeField&) = default;
  TravelTimeField& operator=(const TravelTimeField&) = default;
  TravelTimeField(TravelTimeField&&) noexcept = default;
  TravelTimeField& operator=(TravelTimeField&&) noexcept = default;

  // Incremental update after the speed map changed at `changed` (row-major indices, as returned
  // by SpeedMap::apply). `speeds` is the new map (same grid). The result equals a fresh solve.
  FieldUpdateStats update(const SpeedMap& speeds, const std::vector<std::size_t>& changed);
  // Same, finding the changed cells by comparing with the stored speeds.
  FieldUpdateStats update(const SpeedMap& speeds);
  // Resumes the march from the stored narrow band up to a new time bound.
  void extend_to(double max_time_s);

  // True when a speed change at these cells can alter the field (a changed cell or one of its
  // stencil neighbours has been reached by the wave).
  [[nodiscard]] bool affected_by(const std::vector<std::size_t>& changed) const;

  [[nodiscard]] const Grid2& grid() const { return grid_; }
  [[nodiscard]] const TravelTimeOptions& options() const { return options_; }
  [[nodiscard]] const FieldSources& sources() const { return sources_; }
  // Arrival time at a cell (frozen), kInfiniteTime where not reached or outside the grid.
  [[nodiscard]] double time_at(const Cell& c) const;
  // Bilinear interpolation between the four surrounding cell centres, over the reached ones;
  // kInfiniteTime when the point's own cell is not reached.
  [[nodiscard]] double time_at(const Eigen::Vector2d& p) const;
  // Row-major arrival times (grid().index order), kInfiniteTime where not reached.
  [[nodiscard]] std::vector<double> times() const;
  [[nodiscard]] std::size_t reachable_cells() const;
  // Cells currently in the narrow band (tentative times, not yet frozen).
  [[nodiscard]] std::size_t narrow_band_size() const { return band_cells_; }

  // Steepest descent from p to the source over 8-connected cells (a diagonal step only where
  // both orthogonal cells are passable), shortened where the straight segment stays in passable
  // cells. Starts at p, ends at a source (its point for a point source, else the source cell's
  // centre). nullopt when p is not reached.
  [[nodiscard]] std::optional<std::vector<Eigen::Vector2d>> path_from(
      const Eigen::Vector2d& p) const;

 private:
  enum State : std::uint8_t { kUnknown = 0, kBand = 1, kFrozen = 2, kBlocked = 3, kMarked = 4 };
  struct HeapEntry {
    double t;
    std::int32_t i;
  };

  void initialise();
  void collect_sources();  // source_list_ from sources_
  void seed_sources();     // source_list_ into the band
  [[nodiscard]] double solve_cell(std::int32_t i) const;
  void push_or_decrease(std::int32_t i, double t);
  void march(bool reopen, double floor_s);
  [[nodiscard]] bool stop_now(double top_t, double floor_s) const;
  [[nodiscard]] std::uint8_t speed_class(double speed_mps);
  [[nodiscard]] double slowness(std::int32_t i) const { return palette_[speed_class_[i]]; }
  // The arrays cover box_ (the passable cells, sources and targets; cells outside it are
  // blocked and unreached) plus kPad cells around it.
  [[nodiscard]] std::int32_t padded(const Cell& c) const {
    return static_cast<std::int32_t>((c.y - box_lo_.y + kPad) * stride_ + (c.x - box_lo_.x + kPad));
  }
  [[nodiscard]] Cell unpadded(std::int32_t i) const {
    return {static_cast<int>(i % stride_) - kPad + box_lo_.x,
            static_cast<int>(i / stride_) - kPad + box_lo_.y};
  }
  [[nodiscard]] bool in_box(const Cell& c) const {
    return c.x >= box_lo_.x && c.y >= box_lo_.y && c.x < box_lo_.x + box_width_ &&
           c.y < box_lo_.y + box_height_;
  }
  void allocate(const SpeedMap& speeds);  // box_, stride_ and the arrays' layout
  void grow_to_grid();                    // box_ = the whole grid, the solution unchanged
  [[nodiscard]] double source_time(std::int32_t i) const;  // initial time, inf if no source
  [[nodiscard]] bool is_source(std::int32_t i) const { return source_time(i) < kInfiniteTime; }

  static constexpr int kPad = 2;

  Grid2 grid_;
  TravelTimeOptions options_;
  FieldSources sources_;
  Cell box_lo_;
  int box_width_ = 0;
  int box_height_ = 0;
  std::int32_t stride_ = 0;
  // Arrival times (padded): frozen times, tentative times in the band, inf elsewhere.
  detail::UninitVector<double> t_;
  std::vector<std::uint8_t> state_;
  // Speed per cell as a class into palette_ (s per cell; class 0 = impassable, inf): speed maps
  // hold a handful of distinct speeds, so this costs one byte per cell.
  std::vector<std::uint8_t> speed_class_;
  std::vector<double> palette_;
  std::vector<double> palette_speed_;
  std::vector<std::pair<std::int32_t, double>> source_list_;  // (padded index, time), sorted
  // The narrow band: an exact bucketed priority queue with lazy deletion (an entry is stale when
  // its cell left the band or got a lower time since). Times fall into buckets of width
  // bucket_s_ on a ring of kBuckets; the current bucket is a binary min-heap, later ones plain
  // lists heapified when reached; times beyond the ring wait in overflow_.
  void heap_push(std::int32_t i, double t);
  // A time's bucket: monotone in t, as the queue needs (any such map pops in the same order); a
  // product, not a division, on the march's hot path.
  [[nodiscard]] std::int64_t bucket_of(double t) const {
    return static_cast<std::int64_t>(t * buckets_per_s_);
  }
  [[nodiscard]] bool heap_top(HeapEntry* top);  // false when empty
  void heap_pop_top();
  void heap_reset_bucket_width();
  static constexpr std::int64_t kBuckets = 1024;
  std::vector<std::vector<HeapEntry>> buckets_;
  std::vector<HeapEntry> current_;
  std::vector<HeapEntry> overflow_;
  std::int64_t current_bucket_ = 0;
  std::int64_t overflow_min_bucket_ = std::numeric_limits<std::int64_t>::max();
  std::size_t ring_entries_ = 0;  // entries in buckets_ (not current_, not overflow_)
  double bucket_s_ = 0.0;
  double buckets_per_s_ = 0.0;             // 1 / bucket_s_
  std::vector<std::int32_t> targets_;      // padded indices of stop_at_cells
  std::vector<std::uint8_t> target_flag_;  // 1 at targets (empty when there are none)
  std::size_t targets_left_ = 0;
  std::size_t band_cells_ = 0;  // cells in the band (heap_ may hold stale entries too)
  std::size_t reopened_count_ = 0;
  double frozen_max_s_ = 0.0;  // largest frozen time (the level the march reached)
};

}  // namespace coseek::geometry
