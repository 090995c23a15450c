#pragma once
// Internal to coseek_geometry: the fresh first-order Fast March over a map with one passable
// speed (fmm_uniform_march.cpp, docs/fmm.md "Implementation").

#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace coseek::geometry::detail {

struct UniformMarchResult {
  double frozen_max_s = 0.0;  // largest arrival time
  std::size_t processed = 0;  // cells taken from the queue (reached cells plus re-opened ones)
};

// Marches the whole reachable region from `seeds` (padded index, initial time in s). `t` is the
// padded row-major time array with row stride `stride` and at least two cells of border: +inf at
// passable cells (unreached), -inf at blocked cells (the border included). `slowness_s` is one
// cell's travel time at the passable speed. On return every reached cell holds its arrival time
// (the fixed point of the first-order upwind equations 3.1-3.4); blocked cells are still -inf.
//
// With a finite max_time_s the march stops before the first bucket starting more than one cell's
// time beyond it: every time <= max_time_s then holds its final value, bit for bit (a lowering
// after that point yields a time no earlier than the bucket's start, less rounding); later cells
// hold tentative times (upper bounds) or +inf.
UniformMarchResult uniform_march(double* t, std::int32_t stride, double slowness_s,
                                 const std::vector<std::pair<std::int32_t, double>>& seeds,
                                 double max_time_s = std::numeric_limits<double>::infinity());

}  // namespace coseek::geometry::detail
