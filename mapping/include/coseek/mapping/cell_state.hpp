#pragma once
// The three-valued state of a map cell, shared by the occupancy grid, the map files and LabelMap.

#include <cstdint>

namespace coseek::mapping {

enum class CellState : std::uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

[[nodiscard]] inline const char* to_string(CellState s) {
  switch (s) {
    case CellState::kFree:
      return "free";
    case CellState::kOccupied:
      return "occupied";
    default:
      return "unknown";
  }
}

}  // namespace coseek::mapping
