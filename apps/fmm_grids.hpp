#pragma once
// The grids the Fast Marching benchmarks run on (bench/fmm_bench.cpp, `coseek bench fmm`,
// bench/fmm_vs_skfmm.py), built the same way everywhere.

#include <string>
#include <vector>

#include "coseek/geometry/grid2.hpp"
#include "coseek/geometry/travel_time_field.hpp"

namespace coseek::geometry {

struct FmmBenchmarkGrid {
  std::string name;
  Grid2 grid;  // resolution 0.05 m
  std::vector<Occupancy> occupancy;
  Cell source;  // a free cell; the point source is its centre
};

// "empty": all free, centre source. "maze": serpentine, 1-cell vertical walls every 50 cells
// with a 20-cell gap alternately at the top and the bottom, source in the first corridor.
// "random": 20 % of cells blocked (seeded), centre source (kept free).
[[nodiscard]] FmmBenchmarkGrid fmm_benchmark_grid(const std::string& name, int size = 1000);
[[nodiscard]] std::vector<std::string> fmm_benchmark_grid_names();

// An office-like size x size map explored up to column size/2 (rooms with doors), unknown beyond;
// `reveal` holds the changes that reveal a 2 m x 2 m free patch at the frontier.
struct FmmIncrementalScenario {
  Grid2 grid;
  std::vector<Occupancy> occupancy;
  Cell source;
  std::vector<SpeedMap::Change> reveal;
};
[[nodiscard]] FmmIncrementalScenario fmm_incremental_scenario(int size = 800);

}  // namespace coseek::geometry
