#include "fmm_grids.hpp"

#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"

namespace coseek::geometry {

std::vector<std::string> fmm_benchmark_grid_names() { return {"empty", "maze", "random"}; }

FmmBenchmarkGrid fmm_benchmark_grid(const std::string& name, int size) {
  FmmBenchmarkGrid b;
  b.name = name;
  b.grid.resolution = 0.05;
  b.grid.width = size;
  b.grid.height = size;
  b.occupancy.assign(b.grid.size(), Occupancy::kFree);
  b.source = {size / 2, size / 2};
  if (name == "empty") return b;
  if (name == "maze") {
    constexpr int kSpacing = 50, kGap = 20;
    int wall = 0;
    for (int x = kSpacing; x < size; x += kSpacing, ++wall) {
      const bool gap_at_top = wall % 2 == 0;
      for (int y = 0; y < size; ++y) {
        const bool in_gap = gap_at_top ? y >= size - kGap : y < kGap;
        if (!in_gap) b.occupancy[b.grid.index({x, y})] = Occupancy::kOccupied;
      }
    }
    b.source = {kSpacing / 2, kGap / 2};
    return b;
  }
  if (name == "random") {
    Rng rng(derive_seed(1, "fmm-bench-random"));
    for (auto& o : b.occupancy) {
      if (uniform01(rng) < 0.2) o = Occupancy::kOccupied;
    }
    b.occupancy[b.grid.index(b.source)] = Occupancy::kFree;
    return b;
  }
  throw Error("unknown FMM benchmark grid '" + name + "' (empty, maze, random)");
}

FmmIncrementalScenario fmm_incremental_scenario(int size) {
  FmmIncrementalScenario s;
  s.grid.resolution = 0.05;
  s.grid.width = size;
  s.grid.height = size;
  s.occupancy.assign(s.grid.size(), Occupancy::kUnknown);
  const int known = size / 2;
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < known; ++x) {
      // Rooms 5 m wide: walls every 100 cells with a 1 m door in the middle of each wall.
      const bool wall_x = x % 100 == 99 && x < known - 1 && (y % 100 < 40 || y % 100 >= 60);
      const bool wall_y = y % 100 == 99 && (x % 100 < 40 || x % 100 >= 60);
      s.occupancy[s.grid.index({x, y})] =
          (wall_x || wall_y) ? Occupancy::kOccupied : Occupancy::kFree;
    }
  }
  s.source = {50, 50};
  const int patch = static_cast<int>(2.0 / s.grid.resolution + 0.5);
  const int y0 = size / 2 - patch / 2;
  for (int y = y0; y < y0 + patch; ++y) {
    for (int x = known; x < known + patch; ++x) s.reveal.push_back({{x, y}, Occupancy::kFree});
  }
  return s;
}

}  // namespace coseek::geometry
