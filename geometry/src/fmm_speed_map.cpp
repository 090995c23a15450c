// Speed maps for the Fast Marching Method: occupancy -> speed, with obstacle inflation kept
// incremental by counting, per cell, the occupied cells within the inflation radius.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>

#include "coseek/core/error.hpp"
#include "coseek/geometry/travel_time_field.hpp"

namespace coseek::geometry {

SpeedMap::SpeedMap(const Grid2& grid, std::vector<Occupancy> occupancy, const SpeedOptions& options)
    : grid_(grid), options_(options), occupancy_(std::move(occupancy)) {
  if (occupancy_.size() != grid_.size()) {
    throw Error("speed map: occupancy has " + std::to_string(occupancy_.size()) +
                " cells, the grid " + std::to_string(grid_.size()));
  }
  if (!(options_.nominal_speed_mps > 0.0) || !std::isfinite(options_.nominal_speed_mps)) {
    throw Error("speed map: nominal_speed_mps must be a positive number");
  }
  if (options_.unknown_passable && !(options_.unknown_speed_mps > 0.0)) {
    throw Error("speed map: unknown_speed_mps must be positive when unknown cells are passable");
  }
  if (!(options_.inflation_radius_m >= 0.0)) {
    throw Error("speed map: inflation_radius_m must be >= 0");
  }
  const int r = static_cast<int>(std::floor(options_.inflation_radius_m / grid_.resolution + 1e-9));
  const double r2 = std::pow(options_.inflation_radius_m / grid_.resolution, 2) + 1e-9;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      if (dx * dx + dy * dy <= r2) disk_.push_back({dx, dy});
    }
  }
  blockers_.assign(grid_.size(), 0);
  speed_.assign(grid_.size(), 0.0);
  // Row by row; an occupied cell whose whole disk lies inside the grid adds to its disk's cells
  // through flat offsets, one near the border through add_blocker (bounds tested per cell).
  const int w = grid_.width, h = grid_.height;
  std::vector<std::ptrdiff_t> offsets;
  offsets.reserve(disk_.size());
  for (const Cell& d : disk_) offsets.push_back(static_cast<std::ptrdiff_t>(d.y) * w + d.x);
  for (int y = 0; y < h; ++y) {
    const bool rows_inside = y - r >= 0 && y + r < h;
    const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    for (int x = 0; x < w; ++x) {
      if (occupancy_[row + x] != Occupancy::kOccupied) continue;
      if (rows_inside && x - r >= 0 && x + r < w) {
        std::int32_t* const b = blockers_.data() + row + x;
        for (const std::ptrdiff_t o : offsets) ++b[o];
      } else {
        add_blocker({x, y}, 1, nullptr);
      }
    }
  }
  for (std::size_t i = 0; i < occupancy_.size(); ++i) speed_[i] = speed_for(i);
  row_passable_.assign(static_cast<std::size_t>(h), 0);
  col_passable_.assign(static_cast<std::size_t>(w), 0);
  for (int y = 0; y < h; ++y) {
    const double* row = speed_.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    std::int32_t n = 0;
    for (int x = 0; x < w; ++x) {
      const std::int32_t pass = row[x] > 0.0 ? 1 : 0;
      n += pass;
      col_passable_[static_cast<std::size_t>(x)] += pass;
    }
    row_passable_[static_cast<std::size_t>(y)] = n;
  }
}

bool SpeedMap::passable_bounds(Cell* lo, Cell* hi) const {
  const auto first = [](const std::vector<std::int32_t>& v) {
    return static_cast<int>(std::find_if(v.begin(), v.end(), [](std::int32_t n) { return n > 0; }) -
                            v.begin());
  };
  const auto last = [](const std::vector<std::int32_t>& v) {
    return static_cast<int>(v.rend() - std::find_if(v.rbegin(), v.rend(),
                                                    [](std::int32_t n) { return n > 0; })) -
           1;
  };
  const int y0 = first(row_passable_);
  if (y0 >= static_cast<int>(row_passable_.size())) return false;
  *lo = {first(col_passable_), y0};
  *hi = {last(col_passable_), last(row_passable_)};
  return true;
}

SpeedMap SpeedMap::all_free(const Grid2& grid, const SpeedOptions& options) {
  return SpeedMap(grid, std::vector<Occupancy>(grid.size(), Occupancy::kFree), options);
}

double SpeedMap::speed_for(std::size_t i) const {
  if (blockers_[i] > 0) return 0.0;
  if (occupancy_[i] == Occupancy::kUnknown) {
    return options_.unknown_passable ? options_.unknown_speed_mps : 0.0;
  }
  return options_.nominal_speed_mps;
}

void SpeedMap::add_blocker(const Cell& c, int delta, std::vector<std::size_t>* touched) {
  for (const Cell& d : disk_) {
    const Cell n{c.x + d.x, c.y + d.y};
    if (!grid_.contains(n)) continue;
    const std::size_t i = grid_.index(n);
    blockers_[i] += delta;
    if (touched != nullptr) touched->push_back(i);
  }
}

std::vector<std::size_t> SpeedMap::apply(const std::vector<Change>& changes) {
  std::vector<std::size_t> touched;
  for (const Change& ch : changes) {
    if (!grid_.contains(ch.cell)) {
      throw Error("speed map: change at cell (" + std::to_string(ch.cell.x) + ", " +
                  std::to_string(ch.cell.y) + ") outside the grid");
    }
    const std::size_t i = grid_.index(ch.cell);
    const Occupancy old = occupancy_[i];
    if (old == ch.occupancy) continue;
    if (old == Occupancy::kOccupied) add_blocker(ch.cell, -1, &touched);
    if (ch.occupancy == Occupancy::kOccupied) add_blocker(ch.cell, 1, &touched);
    occupancy_[i] = ch.occupancy;
    touched.push_back(i);
  }
  std::sort(touched.begin(), touched.end());
  touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
  std::vector<std::size_t> changed;
  for (std::size_t i : touched) {
    const double s = speed_for(i);
    if (s != speed_[i]) {
      const std::int32_t delta = (s > 0.0 ? 1 : 0) - (speed_[i] > 0.0 ? 1 : 0);
      if (delta != 0) {
        const Cell c = grid_.cell_at(i);
        row_passable_[static_cast<std::size_t>(c.y)] += delta;
        col_passable_[static_cast<std::size_t>(c.x)] += delta;
      }
      speed_[i] = s;
      changed.push_back(i);
    }
  }
  return changed;
}

std::vector<std::size_t> SpeedMap::set_occupancy(const std::vector<Occupancy>& occupancy) {
  if (occupancy.size() != occupancy_.size()) {
    throw Error("speed map: new occupancy has " + std::to_string(occupancy.size()) +
                " cells, the grid " + std::to_string(occupancy_.size()));
  }
  std::vector<Change> changes;
  for (std::size_t i = 0; i < occupancy.size(); ++i) {
    if (occupancy[i] != occupancy_[i]) changes.push_back({grid_.cell_at(i), occupancy[i]});
  }
  return apply(changes);
}

}  // namespace coseek::geometry
