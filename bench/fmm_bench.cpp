// Fast Marching micro-benchmarks: fresh solves on the benchmark grids and the incremental update
// after revealing a 2 m x 2 m patch at the frontier (docs/fmm.md).

#include <benchmark/benchmark.h>

#include "coseek/geometry/travel_time_field.hpp"
#include "fmm_grids.hpp"

namespace {
namespace g = coseek::geometry;

void BM_FmmSolve(benchmark::State& state, const char* name) {
  const g::FmmBenchmarkGrid b = g::fmm_benchmark_grid(name, static_cast<int>(state.range(0)));
  const g::SpeedMap speeds(b.grid, b.occupancy);
  const g::FieldSources src{{b.grid.center_of(b.source)}, {}};
  for (auto _ : state) {
    g::TravelTimeField f(speeds, src);
    benchmark::DoNotOptimize(f.reachable_cells());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(b.grid.size()));
}
BENCHMARK_CAPTURE(BM_FmmSolve, empty, "empty")->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FmmSolve, maze, "maze")->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FmmSolve, random, "random")->Arg(1000)->Unit(benchmark::kMillisecond);

void BM_FmmIncrementalReveal(benchmark::State& state) {
  const g::FmmIncrementalScenario s = g::fmm_incremental_scenario(800);
  const g::SpeedMap before(s.grid, s.occupancy);
  const g::FieldSources src{{s.grid.center_of(s.source)}, {}};
  const g::TravelTimeField base(before, src);
  for (auto _ : state) {
    state.PauseTiming();
    g::SpeedMap speeds = before;
    g::TravelTimeField field = base;
    state.ResumeTiming();
    field.update(speeds, speeds.apply(s.reveal));
    benchmark::DoNotOptimize(field.reachable_cells());
  }
}
BENCHMARK(BM_FmmIncrementalReveal)->Unit(benchmark::kMicrosecond);

void BM_FmmFreshAfterReveal(benchmark::State& state) {
  const g::FmmIncrementalScenario s = g::fmm_incremental_scenario(800);
  g::SpeedMap speeds(s.grid, s.occupancy);
  (void)speeds.apply(s.reveal);
  const g::FieldSources src{{s.grid.center_of(s.source)}, {}};
  for (auto _ : state) {
    g::TravelTimeField f(speeds, src);
    benchmark::DoNotOptimize(f.reachable_cells());
  }
}
BENCHMARK(BM_FmmFreshAfterReveal)->Unit(benchmark::kMillisecond);

// The robot's person fields on an office-sized map (420 x 420 cells at 0.05 m, explored up to its
// middle): a desk's field (sources on its outline, occupied cells) and a point's field, solved
// back to back as the route prediction does after a map change; argument 1: arrays over the
// passable box only (TravelTimeOptions::crop_to_passable).
g::FmmIncrementalScenario office_map() { return g::fmm_incremental_scenario(420); }

std::vector<g::Cell> block_outline(const g::Grid2& grid, std::vector<g::Occupancy>& occ, g::Cell lo,
                                   g::Cell hi) {
  std::vector<g::Cell> out;
  for (int y = lo.y; y <= hi.y; ++y) {
    for (int x = lo.x; x <= hi.x; ++x) {
      occ[grid.index({x, y})] = g::Occupancy::kOccupied;
      if (x == lo.x || x == hi.x || y == lo.y || y == hi.y) out.push_back({x, y});
    }
  }
  return out;
}

// Fresh solves of one field on the office map; range(0) != 0 crops the arrays to the passable box.
void time_office_field(benchmark::State& state, const g::FmmIncrementalScenario& s,
                       const g::FieldSources& src) {
  const g::SpeedMap speeds(s.grid, s.occupancy);
  g::TravelTimeOptions to;
  to.crop_to_passable = state.range(0) != 0;
  for (auto _ : state) {
    g::TravelTimeField f(speeds, src, to);
    benchmark::DoNotOptimize(f.reachable_cells());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.grid.size()));
}

void BM_FmmOfficeDeskField(benchmark::State& state) {
  g::FmmIncrementalScenario s = office_map();
  const g::Cell c = s.source;
  const auto outline =
      block_outline(s.grid, s.occupancy, {c.x + 10, c.y + 10}, {c.x + 33, c.y + 23});
  time_office_field(state, s, g::FieldSources{{}, outline});
}
BENCHMARK(BM_FmmOfficeDeskField)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_FmmOfficePointField(benchmark::State& state) {
  const g::FmmIncrementalScenario s = office_map();
  time_office_field(state, s, g::FieldSources{{s.grid.center_of(s.source)}, {}});
}
BENCHMARK(BM_FmmOfficePointField)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
