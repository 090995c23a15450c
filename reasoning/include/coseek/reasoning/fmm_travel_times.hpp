#pragma once
// The travel-time oracle on a robot: FMM fields (thesis 3.2) on the occupancy grid, one field per
// desk, frontier or point, kept in a geometry::TravelTimeCache. Desks are sources at their outline
// cells, frontiers at their cells, points by the bilinear query of a field.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <tuple>
#include <vector>

#include <Eigen/Core>

#include "coseek/geometry/grid2.hpp"
#include "coseek/geometry/travel_time_cache.hpp"
#include "coseek/geometry/travel_time_field.hpp"
#include "coseek/reasoning/places.hpp"

namespace coseek::reasoning {

struct FmmTravelTimeOptions {
  double walking_speed_mps = 1.0;  // the person's speed in known free space
  // thesis 3.3.1: the minimum stay between two frontiers is the least travel time through open
  // unknown space; this is the speed assumed there (the thesis gives none).
  double unknown_speed_mps = 1.0;
  // thesis 3.3.1: leaving and re-entering the unknown at the same frontier.
  double same_frontier_min_stay_s = kSameFrontierMinStayS;
  int fmm_order = 1;  // 1 or 2 (geometry::TravelTimeOptions::order)
};

// Thread-compatible, not thread-safe: queries solve fields lazily (the cache is mutable).
class FmmTravelTimes final : public TravelTimeOracle {
 public:
  FmmTravelTimes(const geometry::Grid2& grid, std::vector<geometry::Occupancy> occupancy,
                 const FmmTravelTimeOptions& options = {});
  ~FmmTravelTimes() override;
  FmmTravelTimes(FmmTravelTimes&&) noexcept;
  FmmTravelTimes& operator=(FmmTravelTimes&&) noexcept;

  // A desk: its outline cells (occupied cells, usually; the person reaches the free cells next to
  // them). Replaces earlier cells of that id.
  void set_desk(int id, const std::vector<geometry::Cell>& outline_cells);
  // A frontier: its cells (free cells next to unknown space).
  void set_frontier(int id, const std::vector<geometry::Cell>& cells);
  // Occupancy changes (the map grew): fields are updated incrementally when next asked for.
  void apply(const std::vector<geometry::SpeedMap::Change>& changes);
  // A new occupancy of the same grid, forgetting every desk, frontier and field: the same as a
  // new FmmTravelTimes(grid(), occupancy, options()), keeping the speed map's arrays.
  void reset(std::vector<geometry::Occupancy> occupancy);

  [[nodiscard]] const geometry::Grid2& grid() const { return grid_; }
  [[nodiscard]] const FmmTravelTimeOptions& options() const { return options_; }

  // Desks and frontiers registered with cells are cell-set sources / targets; everything else
  // (points, unregistered desks and frontiers) is the point at its position.
  [[nodiscard]] double time_s(const Place& from, const Place& to) const override;
  // thesis 3.3.1: a field from frontier a through unknown cells (and frontier cells) to b's cells;
  // same_frontier_min_stay_s when a == b; kUnreachable when b cannot be reached that way.
  [[nodiscard]] double min_stay_s(const Place& a, const Place& b) const override;
  // The same field marched only up to limit_s plus a margin (bit for bit the times of the full
  // one there); beyond it, limit_s plus the margin when b's cells are connected to a's through
  // the unknown (a labelling of the unknown's connected parts), kUnreachable when not.
  [[nodiscard]] double min_stay_within_s(const Place& a, const Place& b,
                                         double limit_s) const override;

  // The path (world points) the person would walk from `from` to `to` through known free space,
  // by steepest descent on `to`'s field (geometry::TravelTimeField::path_from); starts at `from`'s
  // position or, for a registered desk or frontier, at its cheapest reachable cell. nullopt when
  // unreachable.
  [[nodiscard]] std::optional<std::vector<Eigen::Vector2d>> path(const Place& from,
                                                                 const Place& to) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  geometry::Grid2 grid_;
  FmmTravelTimeOptions options_;
};

// The cells a closed polygon's edges pass through (world metres -> grid cells inside the grid):
// the outline cells of a desk polygon, for FmmTravelTimes::set_desk.
[[nodiscard]] std::vector<geometry::Cell> outline_cells(
    const geometry::Grid2& grid, const std::vector<Eigen::Vector2d>& polygon);

}  // namespace coseek::reasoning
