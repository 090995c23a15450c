// Occupancy grid and frontier micro-benchmarks. Scans are cast against an analytic office
// raster (20 m x 12 m, inner walls, desks' legs) with the exact traversal; no renderer.

#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "coseek/core/random.hpp"
#include "coseek/mapping/frontiers.hpp"
#include "coseek/mapping/occupancy_grid.hpp"
#include "coseek/mapping/raster_scan.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/scene.hpp"

namespace {

using namespace coseek;

sim::Scene office() {
  sim::Scene s;
  auto wall = [&](double x0, double y0, double x1, double y1) {
    sim::Wall w;
    w.from = {x0, y0};
    w.to = {x1, y1};
    s.walls.push_back(w);
  };
  wall(0, 0, 20, 0);
  wall(20, 0, 20, 12);
  wall(20, 12, 0, 12);
  wall(0, 12, 0, 0);
  wall(8, 0, 8, 5);
  wall(8, 7, 8, 12);
  wall(14, 0, 14, 8);
  for (int i = 0; i < 6; ++i) {
    sim::Desk d;
    d.id = i + 1;
    d.center = {2.0 + 2.0 * (i % 3), 3.0 + 5.0 * (i / 3)};
    s.desks.push_back(d);
  }
  s.robot_start = {4.0, 6.0, 0.0};
  return s;
}

struct World {
  geometry::Grid2 grid;
  std::vector<std::uint8_t> blocked;
  std::vector<mapping::LaserScan> scans;
};

// A 2000 x 2000 grid holding the office; scans along a straight walk through its rooms.
const World& world() {
  static const World w = [] {
    World out;
    const sim::Scene scene = office();
    out.grid.resolution = 0.05;
    out.grid.origin_x = -40.0;
    out.grid.origin_y = -44.0;
    out.grid.width = 2000;
    out.grid.height = 2000;
    out.blocked =
        sim::rasterize_obstacles(sim::build_primitives(scene, {}), out.grid, 0.25, 0.35, 0.0);
    for (int k = 0; k < 60; ++k) {
      const double x = 1.0 + 0.3 * k;
      const geometry::Pose2 p{x, 6.0 + 0.5 * std::sin(0.3 * k), 0.4 * std::sin(0.2 * k)};
      out.scans.push_back(mapping::cast_scan(out.grid, out.blocked, p));
    }
    return out;
  }();
  return w;
}

void BM_LaserScanIntegration(benchmark::State& state) {
  const World& w = world();
  mapping::OccupancyGridOptions o;
  o.grow_on_demand = false;
  mapping::OccupancyGrid grid(w.grid, o);
  for (const auto& s : w.scans) (void)grid.integrate(s);  // a mapped office: steady state
  std::size_t k = 0, visited = 0, skipped = 0;
  for (auto _ : state) {
    const mapping::ScanUpdate u = grid.integrate(w.scans[k++ % w.scans.size()]);
    visited += u.cells_visited;
    skipped += u.blocks_skipped;
    benchmark::DoNotOptimize(u);
  }
  state.counters["cells_visited"] =
      benchmark::Counter(static_cast<double>(visited), benchmark::Counter::kAvgIterations);
  state.counters["blocks_skipped"] =
      benchmark::Counter(static_cast<double>(skipped), benchmark::Counter::kAvgIterations);
  state.SetLabel("1081 beams, 20 m, 0.05 m cells");
}
BENCHMARK(BM_LaserScanIntegration)->Unit(benchmark::kMicrosecond);

void BM_LaserScanFirstVisit(benchmark::State& state) {
  const World& w = world();
  mapping::OccupancyGridOptions o;
  o.grow_on_demand = false;
  for (auto _ : state) {
    state.PauseTiming();
    mapping::OccupancyGrid grid(w.grid, o);
    state.ResumeTiming();
    benchmark::DoNotOptimize(grid.integrate(w.scans[0]));
  }
}
BENCHMARK(BM_LaserScanFirstVisit)->Unit(benchmark::kMicrosecond);

// A young map (five scans of the walk, as `coseek bench mapping`'s timed scans) with cold caches:
// each iteration integrates the sixth scan into a copy of it after 64 MB of other memory traffic.
void BM_LaserScanYoungMapColdCache(benchmark::State& state) {
  const World& w = world();
  mapping::OccupancyGridOptions o;
  o.grow_on_demand = false;
  mapping::OccupancyGrid base(w.grid, o);
  for (std::size_t k = 0; k < 5; ++k) (void)base.integrate(w.scans[k]);
  std::vector<unsigned char> traffic(std::size_t{64} << 20, 1);
  std::size_t updated = 0;
  for (auto _ : state) {
    state.PauseTiming();
    mapping::OccupancyGrid grid = base;
    for (std::size_t i = 0; i < traffic.size(); i += 64) ++traffic[i];
    benchmark::DoNotOptimize(traffic.data());
    state.ResumeTiming();
    const mapping::ScanUpdate u = grid.integrate(w.scans[5]);
    updated += u.cells_updated;
    benchmark::DoNotOptimize(u);
  }
  state.counters["cells_updated"] =
      benchmark::Counter(static_cast<double>(updated), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_LaserScanYoungMapColdCache)->Unit(benchmark::kMicrosecond)->Iterations(60);

// Frontier update after one scan, incremental (arg 1) or full recomputation (arg 0).
void BM_FrontierUpdate(benchmark::State& state) {
  const World& w = world();
  const bool incremental = state.range(0) == 1;
  mapping::OccupancyGridOptions o;
  o.grow_on_demand = false;
  std::size_t k = 0;
  mapping::OccupancyGrid grid(w.grid, o);
  mapping::FrontierMap fm;
  for (auto _ : state) {
    state.PauseTiming();
    if (k % w.scans.size() == 0) {
      grid = mapping::OccupancyGrid(w.grid, o);
      fm = mapping::FrontierMap();
      (void)grid.integrate(w.scans[0]);
      fm.recompute(grid);
      ++k;
    }
    (void)grid.integrate(w.scans[k++ % w.scans.size()]);
    state.ResumeTiming();
    if (incremental) {
      fm.update(grid);
    } else {
      fm.recompute(grid);
    }
    benchmark::DoNotOptimize(fm.frontiers().data());
  }
}
BENCHMARK(BM_FrontierUpdate)->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);

}  // namespace
