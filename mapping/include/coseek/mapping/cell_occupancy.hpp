#pragma once
// Map cell states as the travel-time solver takes them (geometry::Occupancy).

#include <cstdint>
#include <vector>

#include "coseek/geometry/travel_time_field.hpp"
#include "coseek/mapping/cell_state.hpp"

namespace coseek::mapping {

[[nodiscard]] inline geometry::Occupancy occupancy_of(CellState s) {
  switch (s) {
    case CellState::kFree:
      return geometry::Occupancy::kFree;
    case CellState::kOccupied:
      return geometry::Occupancy::kOccupied;
    default:
      return geometry::Occupancy::kUnknown;
  }
}

// Per cell, from CellState bytes (OccupancyGrid::states(), LabelMap::states()).
[[nodiscard]] inline std::vector<geometry::Occupancy> occupancy_of(
    const std::vector<std::uint8_t>& states) {
  std::vector<geometry::Occupancy> occ(states.size());
  for (std::size_t i = 0; i < states.size(); ++i) {
    occ[i] = occupancy_of(static_cast<CellState>(states[i]));
  }
  return occ;
}

}  // namespace coseek::mapping
